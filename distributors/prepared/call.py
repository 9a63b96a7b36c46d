"""One instance per call, for a controller: ``distributor.prepare(r, d, lower, upper)`` → ``solve(gamma, wrench)``.

:meth:`Distributor.distribute <distributors.core.distributor.Distributor.distribute>` is
built for batches: validation, broadcasting, a rank SVD and the re-checks cost
tens of µs whatever the batch size, which is all of it for one instance. A
:class:`PreparedCall` does that work once for the fixed sizes (r, d) and
limits, and then, per call:

1. checks that Γ is (r, d) and w is (d,) (an :class:`~distributors.core.errors.InvalidProblemError`
   naming the shapes otherwise);
2. runs the method's *fast path* where it has one (the compiled d = 2 closed
   forms, the closed forms of any d (the weighted averages of eqs. 14 and 15,
   the switching schemes, master–slave, the minimum norm), the direct quadprog
   and daqp QPs, the minimum-peak LP): preallocated
   buffers, the finite test, a rank certificate, the solve and every check
   ``distribute`` makes (equilibrium, limits, the QP's KKT conditions, the
   LP's dual bound), fused in compiled code around the backend call;
3. hands the instance to ``distribute`` whenever the fast path cannot certify
   an ``OK`` answer: non-finite numbers, a Γ near rank deficiency, an
   infeasible or failed solve, a check that does not pass. ``distribute``
   then decides it, so the statuses and messages are always those of
   ``distribute``; the fast path never decides a status other than ``OK``.

The answer is a :class:`InstanceResult`, the fields of a
:class:`~distributors.core.distribution.Distribution` for one instance, and
``answered_by`` says which path gave it.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from distributors.core.distribution import Distribution, SolverReport, Status
from distributors.core.errors import ConcurrentUseError, InvalidProblemError
from distributors.core.problem import Array, ArrayLike, prepare_problem
from distributors.geometry.cones import FrictionCones
from distributors.kernels.instance import closed_form_checks

if TYPE_CHECKING:
    from distributors.core.distributor import Distributor

FAST = "fast path"
"""``InstanceResult.answered_by`` of an answer that the fast path certified."""

GENERAL = "distribute"
"""``InstanceResult.answered_by`` of an answer that ``distribute`` gave."""


@dataclass(slots=True)
class InstanceResult:
    """What one call of a :class:`PreparedCall` returns: a :class:`~distributors.core.distribution.Distribution` of one instance.

    Attributes
    ----------
    torques : Array
        τ (r,), NaN unless ``status`` is OK.
    status : Status
    residual, relative_residual : float
        ‖Γᵀτ − w‖∞ and its relative form (eq. 7), NaN without an answer.
    limit_violation : float
        Largest amount by which τ leaves [lower, upper].
    messages : str
        Why the status is not OK ('' when it is).
    info : dict
        The method's extra numbers for this instance (e.g. ``peak`` of min-max).
    solver : SolverReport or None
        Solver-backed methods on the ``distribute`` path: what the backend said; None on the fast path.
    cone_violation : float or None
        With friction cones: the largest violation of a cone.
    answered_by : str
        :data:`FAST` or :data:`GENERAL`.
    """

    torques: Array
    status: Status
    residual: float
    relative_residual: float
    limit_violation: float
    messages: str = ""
    info: dict[str, Any] = field(default_factory=dict)
    solver: SolverReport | None = None
    cone_violation: float | None = None
    answered_by: str = FAST

    @property
    def ok(self) -> bool:
        """Whether the status is ``OK``."""
        return self.status == Status.OK

    @classmethod
    def from_distribution(cls, distribution: Distribution) -> InstanceResult:
        """The one instance of a ``distribute`` answer whose batch shape is ()."""
        info = {
            key: (value[()] if isinstance(value, np.ndarray) and value.ndim == 0 else value)
            for key, value in distribution.info.items()
        }
        cone = distribution.cone_violation
        return cls(
            torques=distribution.torques,
            status=Status(int(distribution.status)),
            residual=float(distribution.residual),
            relative_residual=float(distribution.relative_residual),
            limit_violation=float(distribution.limit_violation),
            messages=str(distribution.messages[()]),
            info=info,
            solver=distribution.solver,
            cone_violation=None if cone is None else float(cone),
            answered_by=GENERAL,
        )


FastPath = Callable[[Array, Array], "InstanceResult | None"]
"""``fast(gamma (r, d), wrench (d,))``: a certified OK answer, or None to let ``distribute`` decide."""

ConeFastPath = Callable[[Array, Array, "FrictionCones"], "InstanceResult | None"]
"""``fast(gamma (r, d), wrench (d,), cones)`` with the instance's own cones (a batch of one): a certified answer (OK, or
INFEASIBLE with a checked certificate), or None to let ``distribute`` decide."""

MAX_CONE_LAYOUTS = 16
"""How many cone layouts (contact count, offsets, soft fingers) one prepared call keeps a fast path for: a gait's
contact sets are a handful; a call that meets more than this prepares the oldest one again when it returns."""


@dataclass(frozen=True)
class InstanceLimits:
    """The limits of a :class:`PreparedCall` as (r,) arrays, ±inf where there is none, and what the fast paths need to know."""

    lower: Array
    upper: Array
    given_lower: Array | None
    given_upper: Array | None
    usable: bool
    any_finite: bool


def instance_limits(n_actuators: int, task_dim: int, lower: ArrayLike | None, upper: ArrayLike | None) -> InstanceLimits:
    """Validate the limits once (the errors of ``distribute``: shapes, lower > upper) and keep them as (r,) arrays."""
    problem = prepare_problem(np.zeros((n_actuators, task_dim)), np.zeros(task_dim), lower, upper)
    given_lower = None if problem.lower is None else np.array(problem.lower[0])
    given_upper = None if problem.upper is None else np.array(problem.upper[0])
    low = np.full(n_actuators, -np.inf) if given_lower is None else given_lower.copy()
    high = np.full(n_actuators, np.inf) if given_upper is None else given_upper.copy()
    for array in (low, high):
        array.flags.writeable = False
    any_finite = bool(np.isfinite(low).any() or np.isfinite(high).any())
    return InstanceLimits(low, high, given_lower, given_upper, bool(problem.valid[0]), any_finite)


def first_limits(problem) -> InstanceLimits:
    """The limits of a batch's first instance (a :class:`~distributors.core.problem.ForceProblem`) as a prepared call
    keeps them: what a stage that runs one prepared fast path along a batch of shared limits needs."""
    first = (None if bound is None else bound[0] for bound in (problem.lower, problem.upper))
    return instance_limits(problem.n_actuators, problem.task_dim, *first)


class PreparedCall:
    """``solve(gamma, wrench)`` for one instance of fixed sizes and limits (see the module docstring).

    Made by :meth:`Distributor.prepare <distributors.core.distributor.Distributor.prepare>`.
    One thread at a time: the fast paths keep buffers (and a warm solver model)
    between calls, so a second thread entering while another is inside gets
    :class:`~distributors.core.errors.ConcurrentUseError` (never a wrong
    answer or a crash); prepare one per thread.

    Attributes
    ----------
    distributor : Distributor
    n_actuators, task_dim : int
    limits : InstanceLimits
    has_fast_path : bool
        Whether the method has a fast path for these sizes and limits (else every call is ``distribute``).
    """

    def __init__(
        self,
        distributor: Distributor,
        n_actuators: int,
        task_dim: int,
        lower: ArrayLike | None = None,
        upper: ArrayLike | None = None,
        *,
        cones: FrictionCones | None = None,
    ) -> None:
        for name, value in (("n_actuators", n_actuators), ("task_dim", task_dim)):
            if not isinstance(value, int | np.integer) or isinstance(value, bool) or value < 1:
                raise InvalidProblemError(f"{name} must be a positive integer; got {value!r}")
        if n_actuators < task_dim:
            raise InvalidProblemError(f"need r >= d; got r = {n_actuators}, d = {task_dim}")
        self.distributor = distributor
        self.n_actuators, self.task_dim = int(n_actuators), int(task_dim)
        self.limits = instance_limits(self.n_actuators, self.task_dim, lower, upper)
        distributor._check_redundancy(prepare_problem(np.zeros((self.n_actuators, self.task_dim)), np.zeros(self.task_dim)))
        self.cones = None if cones is None else self._checked_cones(cones)
        fast = (
            None
            if cones is not None or not self.limits.usable
            else distributor._instance_fast(self.n_actuators, self.task_dim, self.limits)
        )
        self._fast: FastPath | None = fast
        self._cone_paths: dict[tuple, ConeFastPath | None] = {}
        if self.cones is not None:
            self._cone_path(self.cones)
        self.has_fast_path = fast is not None if self.cones is None else self._cone_paths[cone_layout(self.cones)] is not None
        self._in_use = threading.Lock()  # taken without waiting: a second thread inside raises, it never races
        # shapes and strides of a C-contiguous float64 Γ and w of these sizes: such inputs are used as they are
        self._layout = ((self.n_actuators, self.task_dim), (8 * self.task_dim, 8), (self.task_dim,), (8,))

    def __repr__(self) -> str:
        return f"PreparedCall({self.distributor!r}, r={self.n_actuators}, d={self.task_dim}, fast path: {self.has_fast_path})"

    def __call__(self, gamma: ArrayLike, wrench: ArrayLike, cones: FrictionCones | None = None) -> InstanceResult:
        """τ for one instance: Γ (r, d), w (d,), and optionally this instance's friction cones.

        Parameters
        ----------
        gamma, wrench : array_like
            Γ (r, d) and w (d,) of the prepared sizes.
        cones : FrictionCones, optional
            The contacts of this instance (a batch of one: maps (1, K, 3, r) or (K, 3, r)). A moving grasp or a
            walking robot changes its force maps and normals at every control cycle, and may change its friction,
            least normal forces or contact count: pass them here at each call. Without them, the cones given to
            ``prepare`` (if any) apply. Methods with a cone fast path (``socp``, ``qp-cones`` on daqp) keep one warm
            solver per contact layout (count, offsets, soft fingers) and update it in place.

        Raises
        ------
        InvalidProblemError
            Γ or w of another shape, or not numeric; cones that are not a :class:`FrictionCones` of one instance
            with r actuators. Bad numbers never raise: the instance is ``INVALID``.
        ConcurrentUseError
            Another thread is inside this call (its work arrays would be shared: wrong answers, or a crash in a
            solver). Prepare one call per thread.
        """
        if not self._in_use.acquire(False):  # positional: a keyword costs 0.15 µs a call
            raise ConcurrentUseError(
                "this prepared call is in use by another thread; a prepared call serves one thread at a time: "
                "prepare one per thread (distributor.prepare(...))"
            )
        try:
            if cones is not None or self.cones is not None:
                return self._solve_with_cones(gamma, wrench, self.cones if cones is None else self._checked_cones(cones))
            gamma, wrench = self._arrays(gamma, wrench)
            fast = self._fast
            answer = None if fast is None else fast(gamma, wrench)
            return self.general(gamma, wrench) if answer is None else answer
        finally:
            self._in_use.release()

    def _checked_cones(self, cones: FrictionCones) -> FrictionCones:
        """``cones`` if they are the cones of one instance with r actuators, else an InvalidProblemError naming them."""
        if not isinstance(cones, FrictionCones):
            raise InvalidProblemError(f"cones must be a FrictionCones; got {type(cones).__name__}")
        if cones.n_actuators != self.n_actuators or cones.force_maps.shape[0] != 1 or cones.normals.shape[0] != 1:
            raise InvalidProblemError(
                f"cones of a prepared call are those of one instance with r = {self.n_actuators}: force_maps (1, K, 3, "
                f"{self.n_actuators}) and normals (1, K, 3); got {cones.force_maps.shape} and {cones.normals.shape}"
            )
        return cones

    def _cone_path(self, cones: FrictionCones) -> ConeFastPath | None:
        """The method's fast path for the layout of ``cones`` (made on first use, kept for :data:`MAX_CONE_LAYOUTS`)."""
        layout = cone_layout(cones)
        if layout not in self._cone_paths:
            if len(self._cone_paths) >= MAX_CONE_LAYOUTS:
                self._cone_paths.pop(next(iter(self._cone_paths)))
            usable = self.limits.usable
            made = self.distributor._instance_fast_cones(self.n_actuators, self.task_dim, self.limits, cones) if usable else None
            self._cone_paths[layout] = made
        return self._cone_paths[layout]

    def _solve_with_cones(self, gamma: ArrayLike, wrench: ArrayLike, cones: FrictionCones) -> InstanceResult:
        """:meth:`__call__` with this instance's cones."""
        gamma, wrench = self._arrays(gamma, wrench)
        fast = self._cone_path(cones)
        # bounds on the normal forces of this instance's own (a contact schedule's): only the paths that say they take them
        if fast is not None and (not cones.per_instance or getattr(fast, "normal_bounds", False)):
            answer = fast(gamma, wrench, cones)
            if answer is not None:
                return answer
        return self.general(gamma, wrench, cones)

    def _arrays(self, gamma: ArrayLike, wrench: ArrayLike) -> tuple[Array, Array]:
        """Γ and w as they are when they already are C-contiguous float64 arrays of the prepared shapes (the common
        case, tested in a few attribute reads that stop at the first that differs), else :meth:`_checked`."""
        gamma_shape, gamma_strides, wrench_shape, wrench_strides = self._layout
        if (
            type(gamma) is np.ndarray
            and type(wrench) is np.ndarray
            and gamma.dtype is _FLOAT64
            and wrench.dtype is _FLOAT64
            and gamma.shape == gamma_shape
            and wrench.shape == wrench_shape
            and gamma.strides == gamma_strides
            and wrench.strides == wrench_strides
        ):
            return gamma, wrench
        return self._checked(gamma, wrench)

    def _checked(self, gamma: ArrayLike, wrench: ArrayLike) -> tuple[Array, Array]:
        """Γ and w as C-contiguous float64 arrays of the prepared shapes, else an InvalidProblemError naming them."""
        gamma = np.ascontiguousarray(_numeric(gamma, "gamma"), dtype=np.float64)
        wrench = np.ascontiguousarray(_numeric(wrench, "wrench"), dtype=np.float64)
        if gamma.shape != (self.n_actuators, self.task_dim) or wrench.shape != (self.task_dim,):
            raise InvalidProblemError(
                f"this call was prepared for gamma ({self.n_actuators}, {self.task_dim}) and wrench ({self.task_dim},); "
                f"got gamma {gamma.shape} and wrench {wrench.shape}"
            )
        return gamma, wrench

    def general(self, gamma: Array, wrench: Array, cones: FrictionCones | None = None) -> InstanceResult:
        """The instance through ``distribute``, with the prepared limits and ``cones`` (default: the prepared ones)."""
        limits = self.limits
        cones = self.cones if cones is None else cones
        return InstanceResult.from_distribution(
            self.distributor.distribute(gamma, wrench, limits.given_lower, limits.given_upper, cones=cones)
        )


def cone_layout(cones: FrictionCones) -> tuple:
    """What a cone fast path is built for: the contact count, whether there are offsets, the soft fingers, and whether
    there are largest normal forces (rows of their own)."""
    torsion = None if cones.torsion is None else tuple((cones.torsion.coefficients > 0).tolist())
    return (cones.count, cones.offsets is not None, torsion, cones.max_normal is not None)


_FLOAT64 = np.dtype(np.float64)
"""numpy's float64 dtype, the one its float64 arrays carry (a byte-swapped twin is another object, and is converted)."""


def _scalar(value: Any) -> Any:
    return value[()] if isinstance(value, np.ndarray) and value.ndim == 0 else value


def _numeric(value: ArrayLike, name: str) -> np.ndarray:
    array = np.asarray(value)
    if not (np.issubdtype(array.dtype, np.number) or array.dtype == np.bool_) or np.issubdtype(array.dtype, np.complexfloating):
        raise InvalidProblemError(f"{name} must be a real numeric array; got dtype {array.dtype}")
    return array


def closed_form_d2(
    run: Callable[[Array, Array, Array, np.ndarray, Array, Array], None], n_actuators: int, limits: InstanceLimits, rtol: float
) -> FastPath:
    """The fast path of a compiled d = 2 closed form.

    ``run(gamma (1, r, 2), wrench (1, 2), τ, status, residual, relative)`` is
    its batch kernel, which tests the numbers and the rank as ``distribute``
    does; an OK answer that is finite and whose relative residual meets
    ``rtol`` (the last check of ``distribute``) is returned, with its limit
    violation; any other goes to ``distribute`` (which calls the answer of a
    method that does not balance the wrench ``UNBALANCED``).
    """

    torques, status = np.empty((1, n_actuators)), np.empty(1, dtype=np.int8)
    residual, relative = np.empty(1), np.empty(1)
    lower, upper = limits.lower, limits.upper

    def fast(gamma: Array, wrench: Array) -> InstanceResult | None:
        run(gamma[None], wrench[None], torques, status, residual, relative)
        violation = closed_form_checks(torques, status, relative, lower, upper, rtol)
        if violation < 0.0:
            return None
        return InstanceResult(torques[0].copy(), Status.OK, residual.item(), relative.item(), violation)

    return fast


def timed_out(started: float, time_limit: float | None) -> bool:
    """Whether a solve that started at ``started`` (``time.perf_counter``) ran past ``time_limit`` s."""
    return time_limit is not None and time.perf_counter() - started > time_limit
