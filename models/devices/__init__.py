"""Devices: one per file, each composing laws, thermal model and elements into a Device."""
