"""The applications: the interactive figure, pictures, the bench and the command line.

The only layer that imports matplotlib (inside `plotting` and `figure`).
"""
