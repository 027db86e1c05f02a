"""Viewers and video writing (the core never imports these)."""
