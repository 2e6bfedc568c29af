"""GOM, the global optimisation method (Lu & O'Connor 1999, Eq. 3–6).

For every frame, find the generalised coordinates ξ of the linked model
that minimise ``f(ξ) = [P − P'(ξ)]ᵀ W [P − P'(ξ)]``, with
``W_i = I / e_i`` per segment and ``e_i`` the segment's SOM residual. The
joint constraints are part of the model, so joints never dislocate.

The solver is a damped Newton (Levenberg–Marquardt) iteration, every frame
its own problem. A rotation increment δ about world axis ``a`` at a joint
centre ``c`` moves every marker ``x`` downstream of it by ``δ a × (x − c)``;
a root translation moves every marker by the same amount. So JᵀWJ, JᵀWr and
the second-order part of the Hessian are built from per-segment marker
moments, with no Jacobian formed; the full (Newton) Hessian is used where
its damped form is positive definite, Gauss–Newton elsewhere. Rotations are
updated multiplicatively (on SO(3)), so no Euler-angle singularity is met.
A step is accepted unless it raises the cost by more than the cost's own
rounding noise, so frames converge to the optimum rather than stop where
the cost's last digits are noise; they stop at a step below ``xtol``.

The package, by job:

- :mod:`.options`: :class:`GomOptions` and the rules' constants;
- :mod:`.problem`: :class:`Problem`, built once per model: Eq. (3), the
  retraction, the normal equations (moments, and the dense check);
- :mod:`.solver`: :func:`solve`, the compiled kernel (:mod:`.kernel`,
  Numba) or the same algorithm in numpy;
- :mod:`.initial`: the SOM/TA start and the weights;
- :mod:`.trials`: trials in, :class:`~bonepose.methods.base.Reconstruction` out;
- :mod:`.reference`: the ``least_squares`` solve the tests hold it against.
"""

from bonepose._shared.lazy import attach_stub

__getattr__, __dir__, __all__ = attach_stub(__name__, __file__)
