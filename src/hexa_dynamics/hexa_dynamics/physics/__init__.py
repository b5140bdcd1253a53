"""The physics core: the models, their integrators and compiled kernels, the world. Pure Python + numpy/scipy."""
