"""The serial host: a sender state machine with a bounded window of unacknowledged lines, over a transport."""
