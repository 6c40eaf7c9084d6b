"""Warp kernels. Each file is one Warp module; its kernels are generic over the precision.

``instantiate`` registers the float32 and float64 overloads of every generic kernel in a module
when it is imported, so that each module compiles once (both precisions together) instead of
once per overload added at launch time, and its cache entry is the same on every run.
"""

from typing import Any

import warp as wp

VECTOR_ARGUMENTS = ("points",)  # generic arrays of 3-vectors; every other generic array is scalar
VECTOR_VALUES = ("period", "box_lo")  # generic (non-array) arguments that are 3-vectors: the periodic box
PRECISIONS = ((wp.float32, wp.vec3f), (wp.float64, wp.vec3d))


def concrete_type(arg, scalar, vector, vectors=VECTOR_ARGUMENTS):
    """The concrete type of a generic kernel argument in precision (``scalar``, ``vector``)."""
    t = arg.type
    if t is Any:
        return vector if arg.label in VECTOR_VALUES else scalar
    if isinstance(t, wp.array) and t.dtype is Any:
        dtype = vector if arg.label in vectors else scalar
        return wp.array(dtype=dtype, ndim=t.ndim)
    return t


def instantiate(namespace: dict, vectors: tuple = VECTOR_ARGUMENTS) -> None:
    """Register both precisions' overloads of every generic kernel found in ``namespace``;
    ``vectors`` names the generic array arguments that hold 3-vectors (default: ``points``)."""
    for value in list(namespace.values()):
        if isinstance(value, wp.Kernel) and value.is_generic:
            for scalar, vector in PRECISIONS:
                wp.overload(value, [concrete_type(a, scalar, vector, vectors) for a in value.adj.args])
