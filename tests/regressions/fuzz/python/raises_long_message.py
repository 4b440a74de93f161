# the whole 5,000-character message was the error line
raise ValueError('x' * 5000)
