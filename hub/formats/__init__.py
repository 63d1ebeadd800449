"""Readers and writers for the motion file formats of our sources and our users."""
