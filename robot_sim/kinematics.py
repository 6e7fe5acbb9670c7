"""Forward and inverse kinematics of the arm's tcp with Pinocchio, from the same MJCF MuJoCo simulates.

Pinocchio reads assets/robots/ur5e/ur5e.xml (pin.buildModelFromMJCF turns its sites into frames);
the two finger slide joints are locked at 0 (pin.buildReducedModel), which leaves the six arm
joints in the order of robot_sim.assets.ARM_JOINTS. Frames and poses are in the world frame of
that file (MuJoCo's world), lengths in metres, angles in radians.

IK is Levenberg-Marquardt damped least squares on the SE(3) error log6(T_world_tcp^-1 T_world_target)
with the damping of Sugihara (2011): lambda = E + lambda_min, E = 1/2 |e|^2, which is large far
from the target (robust steps) and vanishes near it (quadratic convergence). Joint limits are
enforced by clipping every step. A solve starts from the given seed and restarts from random
configurations drawn from a generator seeded by `seed`, so answers are deterministic.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from robot_sim.assets import ARM_JOINTS, ARM_XML, FINGER_JOINTS, TCP_SITE, home_q
from robot_sim.errors import RobotModelError


@dataclass(frozen=True)
class IKConfig:
    """Settings of the IK solver.

    Attributes:
        tol_pos: position tolerance of a success [m].
        tol_rot: rotation tolerance of a success [rad].
        max_iterations: iterations per start before giving up on it.
        restarts: random starts tried after the seed fails (0: the seed only).
        lambda_min: damping floor, keeps steps finite at singularities [-].
        max_step: largest joint change per iteration [rad].
        rot_weight: weight of the rotation error against the position error [m/rad].
        stall_iterations: give up on a start when the error has not halved in this many iterations.
    """

    tol_pos: float = 1e-6
    tol_rot: float = 1e-5
    max_iterations: int = 60
    restarts: int = 10
    lambda_min: float = 1e-6
    max_step: float = 0.6
    rot_weight: float = 0.3
    stall_iterations: int = 12


@dataclass(frozen=True)
class IKResult:
    """What an IK solve found: the best configuration over all starts.

    Attributes:
        q: joint positions [rad], within the limits.
        success: both errors within the tolerances.
        iterations: iterations summed over every start tried.
        error_pos: |p_tcp(q) - p_target| [m].
        error_rot: angle of R_tcp(q)^T R_target [rad].
        starts: how many starts were tried (1 = the seed alone).
    """

    q: np.ndarray
    success: bool
    iterations: int
    error_pos: float
    error_rot: float
    starts: int = 1


@dataclass(frozen=True, eq=False)
class ArmKinematics:
    """Pinocchio model of the arm with the tcp frame.

    Attributes:
        mjcf_path: the arm MJCF (the file scene.xml includes).
        frame: the frame solved for (an MJCF site or body name).
        config: IK settings.
    """

    mjcf_path: Path = ARM_XML
    frame: str = TCP_SITE
    config: IKConfig = field(default_factory=IKConfig)

    def __post_init__(self) -> None:
        path = Path(self.mjcf_path)
        if not path.is_file():
            raise RobotModelError(f"arm MJCF not found: {path}")
        full = pin.buildModelFromMJCF(str(path))
        if isinstance(full, tuple):  # some Pinocchio versions also return constraint models
            full = full[0]
        lock = [full.getJointId(n) for n in FINGER_JOINTS if full.existJointName(n)]
        model = pin.buildReducedModel(full, lock, pin.neutral(full)) if lock else full
        names = tuple(model.names[1:])
        if names != ARM_JOINTS:
            raise RobotModelError(f"{path} gives joints {names} after locking the fingers, expected {ARM_JOINTS}")
        if not model.existFrame(self.frame):
            raise RobotModelError(f"{path} has no frame '{self.frame}' (Pinocchio makes frames of sites and bodies)")
        object.__setattr__(self, "model", model)
        object.__setattr__(self, "data", model.createData())
        object.__setattr__(self, "frame_id", model.getFrameId(self.frame))
        object.__setattr__(self, "lower", np.array(model.lowerPositionLimit, float))
        object.__setattr__(self, "upper", np.array(model.upperPositionLimit, float))

    @property
    def nq(self) -> int:
        return self.model.nq

    @property
    def q_home(self) -> np.ndarray:
        """The scene's home keyframe [rad], the default IK seed."""
        return home_q().copy()

    def clip(self, q: np.ndarray) -> np.ndarray:
        return np.clip(q, self.lower, self.upper)

    def within_limits(self, q: np.ndarray, tol: float = 1e-9) -> bool:
        q = np.asarray(q, float)
        return bool(np.all(q >= self.lower - tol) and np.all(q <= self.upper + tol))

    def random_q(self, rng: np.random.Generator, span: float | None = None) -> np.ndarray:
        """A uniform configuration within the limits (or within +-span of 0, clipped to them) [rad]."""
        lo, hi = self.lower, self.upper
        if span is not None:
            lo, hi = np.maximum(lo, -span), np.minimum(hi, span)
        return rng.uniform(lo, hi)

    def fk(self, q: np.ndarray, frame: str | None = None) -> np.ndarray:
        """T_world_frame (4x4) at joint positions q [rad]; translation [m]."""
        q = self._as_q(q)
        fid = self.frame_id if frame is None else self._frame_id(frame)
        pin.forwardKinematics(self.model, self.data, q)
        pin.updateFramePlacement(self.model, self.data, fid)
        return self.data.oMf[fid].homogeneous.copy()

    def ik(
        self,
        T_world_target: np.ndarray,
        q_seed: np.ndarray | None = None,
        *,
        seed: int = 0,
        config: IKConfig | None = None,
    ) -> IKResult:
        """Joint positions putting the frame at T_world_target (4x4, translation [m]).

        Starts at q_seed (default: home), then restarts from random configurations (generator
        seeded by `seed`) until one converges. Never raises for an unreachable target: the result
        then has success False and the best configuration found.
        """
        cfg = config or self.config
        T = np.asarray(T_world_target, float)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            raise RobotModelError(f"IK target must be a finite 4x4 pose, got shape {T.shape}")
        oMdes = pin.SE3(T[:3, :3], T[:3, 3])
        start = self.q_home if q_seed is None else self._as_q(q_seed)
        rng = None
        best: tuple[float, np.ndarray, float, float] | None = None
        total = 0
        for k in range(cfg.restarts + 1):
            if k == 0:
                q0 = start
            else:
                rng = rng or np.random.default_rng(seed)
                q0 = self.random_q(rng, span=np.pi)
            q, it, ep, er = self._solve_from(oMdes, q0, cfg)
            total += it
            score = ep + cfg.rot_weight * er
            if best is None or score < best[0]:
                best = (score, q, ep, er)
            if ep <= cfg.tol_pos and er <= cfg.tol_rot:
                return IKResult(q, True, total, ep, er, k + 1)
        _, q, ep, er = best
        return IKResult(q, False, total, ep, er, cfg.restarts + 1)

    # -- internals ---------------------------------------------------------------------------
    def _solve_from(self, oMdes: pin.SE3, q0: np.ndarray, cfg: IKConfig) -> tuple[np.ndarray, int, float, float]:
        model, data, fid = self.model, self.data, self.frame_id
        w = np.array([1.0, 1.0, 1.0, cfg.rot_weight, cfg.rot_weight, cfg.rot_weight])
        q = self.clip(np.array(q0, float))
        best_e, best_it = np.inf, 0
        ep = er = np.inf
        eye = np.eye(model.nv)
        it = 0
        for it in range(1, cfg.max_iterations + 1):
            pin.forwardKinematics(model, data, q)
            oMf = pin.updateFramePlacement(model, data, fid)
            iMd = oMf.actInv(oMdes)  # the target seen from the current tcp frame
            e = pin.log6(iMd).vector
            ep = float(np.linalg.norm(oMdes.translation - oMf.translation))
            er = float(np.linalg.norm(e[3:]))
            if ep <= cfg.tol_pos and er <= cfg.tol_rot:
                return q, it, ep, er
            we = w * e
            energy = 0.5 * float(we @ we)
            if energy < 0.25 * best_e:
                best_e, best_it = energy, it
            elif it - best_it > cfg.stall_iterations:
                break
            # d log6(T^-1 T_des) / dq = -Jlog6(iMd^-1) J_local; the LM step solves
            # (J^T W J + lambda I) dq = -J^T W e.
            J = -pin.Jlog6(iMd.inverse()) @ pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL)
            Jw = J * w[:, None]
            dq = np.linalg.solve(Jw.T @ Jw + (energy + cfg.lambda_min) * eye, -Jw.T @ we)
            step = np.max(np.abs(dq))
            if step > cfg.max_step:
                dq *= cfg.max_step / step
            q = self.clip(q + dq)
        # Errors at the final q (the loop's last step was not evaluated).
        pin.forwardKinematics(model, data, q)
        oMf = pin.updateFramePlacement(model, data, fid)
        ep = float(np.linalg.norm(oMdes.translation - oMf.translation))
        er = float(np.linalg.norm(pin.log3(oMf.rotation.T @ oMdes.rotation)))
        return q, it, ep, er

    def _as_q(self, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, float).reshape(-1)
        if q.shape != (self.nq,):
            raise RobotModelError(f"expected {self.nq} joint positions ({', '.join(ARM_JOINTS)}), got {q.shape[0]}")
        return q

    def _frame_id(self, frame: str) -> int:
        if not self.model.existFrame(frame):
            names = [f.name for f in self.model.frames]
            raise RobotModelError(f"unknown frame {frame!r}; frames: {', '.join(names)}")
        return self.model.getFrameId(frame)
