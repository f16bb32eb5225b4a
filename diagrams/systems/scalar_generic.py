"""Float and AutoDiffXd evaluation of compiled, complex-step-ready kernels.

The package's Drake systems keep their arithmetic in numba-compiled kernels
written once for any element type (`diagrams.systems.kane_kernel`,
`diagrams.systems.controller_kernels`).  For ``float`` a system calls its kernel
directly.  For ``AutoDiffXd`` it splits the inputs into values and gradients,
evaluates the kernel at ``z + i h dz_j`` for every derivative direction j
(complex step: the imaginary part is h J dz_j to O(h^3), exact to rounding,
no subtractive cancellation) and rebuilds AutoDiffXd outputs with the chain
rule.  Kernels must therefore be analytic: no abs, no comparisons on values,
no pivoting.
"""

from __future__ import annotations

import numpy as np
from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, ExtractValue, InitializeAutoDiff

#: Scalar types of every TemplateSystem in the package (no symbolic Expression:
#: the kernels are compiled numerics).
SCALAR_TYPES = [float, AutoDiffXd]

#: Complex-step size; any tiny number works, the method has no cancellation.
COMPLEX_STEP = 1e-100


def values_and_gradients(parts):
    """Concatenated float values and gradients (padded to one width) of AutoDiffXd arrays."""
    values, grads = [], []
    width = 0
    for p in parts:
        p = np.asarray(p).reshape(-1)
        if p.size == 0:
            continue
        if p.dtype != object:  # plain numbers: no derivatives
            values.append(p.astype(float))
            grads.append(np.zeros((p.size, 0)))
            continue
        values.append(np.asarray(ExtractValue(p), float).reshape(-1))
        g = np.asarray(ExtractGradient(p), float).reshape(p.size, -1)
        grads.append(g)
        width = max(width, g.shape[1])
    if not values:
        return np.zeros(0), np.zeros((0, 0))
    dz = np.zeros((sum(v.size for v in values), width))
    row = 0
    for g in grads:
        dz[row:row + g.shape[0], :g.shape[1]] = g
        row += g.shape[0]
    return np.concatenate(values), dz


def evaluate(kernel, parts, args, num_outputs, is_float):
    """``kernel(z, *args, out)`` for float or AutoDiffXd `parts` (concatenated into z)."""
    if is_float:
        out = np.empty(num_outputs)
        kernel(np.concatenate(parts), *args, out)
        return out
    z, dz = values_and_gradients(parts)
    out = np.empty(num_outputs)
    kernel(z, *args, out)
    k = dz.shape[1]
    D = np.empty((num_outputs, k))
    if k:
        oc = np.empty(num_outputs, np.complex128)
        for c in range(k):
            kernel(z + 1j * COMPLEX_STEP * dz[:, c], *args, oc)
            D[:, c] = oc.imag / COMPLEX_STEP
    return InitializeAutoDiff(out, D).reshape(-1)
