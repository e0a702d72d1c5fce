"""Overhead-camera videos -> marker tracks -> cam angle with its uncertainty.

Empty until the Vision issue lands: the package exists so the layout of the design card
holds from the first commit.
"""
