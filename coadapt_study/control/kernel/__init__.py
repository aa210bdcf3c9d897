"""The compiled (numba) controller tick and what it is compiled from: packed layouts, algebra, the task
reference, and the jit options with their on-disk cache."""
