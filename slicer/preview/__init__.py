"""Pictures: shaded renders of a model, G-code thumbnails and layer previews."""
