"""The core: arm, torus math, scenes and their formats, collision, the C-space map, paths, files.

Imports neither matplotlib, nor ompl, nor `planners`; the public names are re-exported by
`cspace_assist` itself.
"""
