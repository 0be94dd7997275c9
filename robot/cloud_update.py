"""Belief update on the real camera's point cloud (eq. 11), for episodes judged in SAPIEN.

Each particle state is advanced by the domain's own (deterministic) dynamics; its predicted cloud is the
fused before-cloud with every link moved by its hypothesised joint, restricted to what the execution camera
would see (``visibility``); the observed cloud is restricted to points the camera saw before the episode
(newly exposed insides cannot be predicted by any particle). log Z = log N(d; 0, sigma^2) with d the
configured distance (``ObservationModelConfig``: by default the 95th percentile over what changed from the
fused before-cloud, ``changed``; or over every point, ``percentile``; or Hausdorff as in the paper).
After a pull that moved a part, the least likely particles are replaced by the joint the motion shows and the
part's segment by the points that moved with it (``motion_fit``; ``perception.belief.motion``).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from perception.belief.motion import FittedMotion, MotionFitConfig, fit_motion, refined_segment
from perception.observation.likelihood import ObservationModel, ObservationModelConfig
from perception.observation.scene import PredictedScene
from perception.observation.visibility import PinholeCamera, VisibilityConfig, moved_visible_mask, seen_before_mask
from planning.core.belief import ParticleBelief
from robot.controllers import OPENS
from robot.domain import ManipulationPOMDP
from robot.kinematics import REVOLUTE, Joint, move

FITTED_PULLS = ("PullH", "PullV")
"""The actions after which the update fits the motion (``perception.belief.motion``): pulls, which move a part
toward the camera as the fit assumes; a Push moves it away, an Open along the hypothesis it executes."""


@dataclass
class CloudUpdateInfo:
    log_likelihoods: np.ndarray
    distances: np.ndarray | None
    depleted: bool
    refit: list[int] = field(default_factory=list)
    """Hypotheses whose joint of the acted-on link this update replaced by the pull's fitted motion."""


class CloudUpdater:
    """``update(belief, action, obs, rng)`` with ``obs`` a judge observation: ("cloud", (N, 3)) or symbolic.

    camera: the execution camera; before_depth: its (H, W) depth image before the episode (metres).
    """

    def __init__(self, domain: ManipulationPOMDP, camera: PinholeCamera, before_depth: np.ndarray,
                 observation: ObservationModelConfig = ObservationModelConfig(),
                 visibility: VisibilityConfig = VisibilityConfig(),
                 amount_fractions: tuple[float, ...] = (0.0, 0.25, 0.5, 0.7, 0.8, 0.9, 1.0, 1.1),
                 motion_fit: MotionFitConfig = MotionFitConfig()):
        self.domain, self.camera, self.before_depth = domain, camera, before_depth
        self.model, self.visibility = ObservationModel(observation), visibility
        self.amount_fractions, self.motion_fit = amount_fractions, motion_fit

    def predicted_points(self, state) -> tuple[np.ndarray, np.ndarray]:
        """((n, 3) world points particle ``state`` predicts the execution camera sees, (n,) bool which of
        them its joints moved)."""
        model = self.domain.model
        belief, i, q = model.belief, state[0], state[1]
        points, moved = belief.points.copy(), np.zeros(len(belief.points), bool)
        for k in range(model.num_links):
            dq = q[k] - model.current[i, k]
            if abs(dq) > 1e-9:
                seg = belief.segments[k]
                points[seg] = move(model.joints[i][k], dq, points[seg])
                moved |= seg
        keep = moved_visible_mask(points, moved, self.camera, self.visibility, self.before_depth)
        return points[keep], moved[keep]

    def predicted_cloud(self, state) -> np.ndarray:
        """(n, 3) world points particle ``state`` predicts the execution camera sees."""
        return self.predicted_points(state)[0]

    def cloud_log_likelihood(self, cloud: np.ndarray, states: list) -> tuple[np.ndarray, np.ndarray]:
        """(P,) log-likelihoods and (P,) distances (m) of ``cloud`` (N, 3) world for each next state."""
        observed = cloud[seen_before_mask(cloud, self.camera, self.before_depth, self.visibility)]
        if len(observed) == 0:
            raise ValueError("cloud update: the camera sees no point it saw before (empty observation)")
        clouds = [self.predicted_cloud(s) for s in states]
        alive = [len(c) > 0 for c in clouds]
        scene = PredictedScene(tuple(c for c in clouds if len(c)), np.arange(sum(alive))[:, None],
                               np.tile(np.eye(4), (sum(alive), 1, 1, 1)))
        distances = np.full(len(states), np.inf)
        distances[np.array(alive)] = self.model.distances(observed, scene, before=self.domain.model.belief.points)
        return self.model.log_density(distances), distances

    def amount_candidates(self, before, after, link: int) -> list:
        """States like ``after`` whose ``link`` moved by each of ``amount_fractions`` of the predicted motion
        from ``before`` (the compliant hand's lag makes the real amount uncertain; it is a nuisance the
        update maximises over, and the particle keeps the amount that explains the cloud best)."""
        q0, q1 = before[1][link], after[1][link]
        out = []
        for f in self.amount_fractions:
            q = after[1][:link] + (q0 + f * (q1 - q0),) + after[1][link + 1:]
            out.append((after[0], q) + tuple(after[2:]))
        return out

    def update(self, belief: ParticleBelief, action, obs, rng) -> tuple[ParticleBelief, CloudUpdateInfo]:
        """Advance every particle by ``action`` and weight it by ``obs``; a depleted update (no particle
        explains ``obs``) keeps the prior weights and says so in the info."""
        states = [self.domain.step(s, action, rng).next_state for s in belief.particles]
        distances, fit = None, None
        if obs[0] == "cloud":
            link = int(action[0].split(":")[1])
            if action[0].split(":")[0] in FITTED_PULLS and self.motion_fit.particles > 0:
                fit = self._fit(belief, link, obs[1], rng)
            options = [self.amount_candidates(b, a, link) for b, a in zip(belief.particles, states)]
            flat = [c for group in options for c in group]
            loglik, distances = self.cloud_log_likelihood(obs[1], flat)
            loglik, distances = loglik.reshape(len(states), -1), distances.reshape(len(states), -1)
            best = loglik.argmax(axis=1)
            states = [group[b] for group, b in zip(options, best)]
            if action[0].split(":")[0] in OPENS:
                learn_open_limits(self.domain, link, [self.amount_fractions[b] for b in best], states)
            loglik, distances = loglik[np.arange(len(states)), best], distances[np.arange(len(states)), best]
            loglik = np.where([s[4] for s in states], -np.inf, loglik)  # predicted the episode to end
        else:
            loglik = np.array([self.domain.obs_log_likelihood(obs, s, action) for s in states])
        prior = np.log(np.maximum(belief.weights, 1e-300))
        refit = [] if fit is None else self._refit(fit, belief, states, prior, loglik, distances, link, obs[1], rng)
        post = np.where((belief.weights > 0) | np.isin(np.arange(len(states)), refit), prior + loglik, -np.inf)
        depleted = not np.isfinite(post).any()
        if depleted:
            return ParticleBelief(states, belief.weights.copy()), CloudUpdateInfo(loglik, distances, True, refit)
        weights = np.exp(post - post.max())
        return ParticleBelief(states, weights), CloudUpdateInfo(loglik, distances, False, refit)

    def _fit(self, belief: ParticleBelief, link: int, cloud: np.ndarray, rng) -> FittedMotion | None:
        """The joint a pull's ``cloud`` shows ``link`` moving about (``perception.belief.motion``), with the
        link's segment refined to the points it shows moving with it (``domain.set_segment``); None when
        the cloud shows no clear motion, or when particles share a hypothesis (here each particle is one)."""
        ids = [s[0] for s in belief.particles]
        if len(set(ids)) != len(ids):
            return None
        model = self.domain.model
        points, segments = model.belief.points, model.belief.segments
        observed = cloud[seen_before_mask(cloud, self.camera, self.before_depth, self.visibility)]
        viewer = np.linalg.inv(self.camera.extrinsics)[:3, 3]
        fit = fit_motion(points[segments[link]], points, observed, viewer, self.motion_fit, rng)
        if fit is not None:
            mask = refined_segment(fit, points, segments, link, observed, self.motion_fit)
            if mask.sum() >= self.motion_fit.min_points and (mask != segments[link]).any():
                self.domain.set_segment(link, mask)
        return fit

    def _refit(self, fit: FittedMotion, belief: ParticleBelief, states: list, prior: np.ndarray,
               loglik: np.ndarray, distances: np.ndarray, link: int, cloud: np.ndarray, rng) -> list[int]:
        """Replace the ``motion_fit.particles`` least likely particles' joint of ``link`` by ``fit``, in place:
        their states (``states``), prior (the mean prior weight: a proposal from the data, not a survivor)
        and likelihood under the same model. Returns the replaced particles' positions."""
        model = self.domain.model
        kind = fit.joint_type  # the same indices as robot.kinematics
        same = [model.joints[i][link].upper for i in range(model.num_particles) if model.joints[i][link].kind == kind]
        upper = max(same) if same else (np.pi / 2 if kind == REVOLUTE else 0.5)
        slots = list(np.argsort(prior + loglik, kind="stable")[:min(self.motion_fit.particles, len(states))])
        new_states = []
        for n, j in enumerate(slots):
            origin = fit.origin
            if kind == REVOLUTE and n > 0:  # the first keeps the fit; the others spread its uncertainty
                shift = rng.normal(0.0, self.motion_fit.jitter, 3)
                origin = origin + shift - (shift @ fit.axis) * fit.axis
            i, q, held, base, _ = belief.particles[j]
            self.domain.set_joint(i, link, Joint(kind, fit.axis, origin, 0.0, float(max(upper, fit.amount))), 0.0)
            new_states.append((i, q[:link] + (float(fit.amount),) + q[link + 1:], held, base, False))
        new_loglik, new_distances = self.cloud_log_likelihood(cloud, new_states)
        live = belief.weights > 0
        mean_prior = np.log(np.maximum(belief.weights[live].mean() if live.any() else 1.0, 1e-300))
        for j, state, ll, d in zip(slots, new_states, new_loglik, new_distances):
            states[j], prior[j], loglik[j], distances[j] = state, mean_prior, ll, d
        return [int(j) for j in slots]


def learn_open_limits(domain: ManipulationPOMDP, link: int, fractions: list[float], states: list) -> None:
    """After an Open on ``link``: where the cloud says the link stopped short of where the hypothesis'
    guarded move was sent (its upper limit; ``fractions[j]`` in (0, 1) of the predicted motion), the joint
    of that particle's hypothesis ends where the link stopped, so its range shrinks to the observed value.

    Without this a hypothesis whose range is longer than the true one reads a drawer pulled out to its
    true end as half open, and the planner opens it again, dragging the object. A link that did not move
    (fraction 0) or went as predicted keeps its range."""
    joints = domain.model.joints
    for f, state in zip(fractions, states):
        i, q = state[0], state[1][link]
        joint = joints[i][link]
        if 0.0 < f < 1.0 and joint.lower < q < joint.upper:
            joints[i][link] = joint._replace(upper=float(q))
