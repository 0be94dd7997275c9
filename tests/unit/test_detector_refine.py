"""Depth refinement of the detector's axes and origins (perception/detector/refine.py)."""
import numpy as np
import pytest

from perception.detector.config import MOTION_TYPES
from perception.detector.metrics import axis_angle_deg, point_line_distance
from perception.detector.refine import RefineConfig, part_frame, refine_detections, refine_joint

PRISMATIC, REVOLUTE, FIXED = (MOTION_TYPES.index(t) for t in ("prismatic", "revolute", "fixed"))


def rotation(axis, deg):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    a = np.deg2rad(deg)
    return np.eye(3) + np.sin(a) * k + (1 - np.cos(a)) * k @ k


# A 0.4 m (x) by 0.3 m (y) panel 1.6 m in front of the camera, turned 30 deg about the vertical, tilted 20 deg.
R = rotation([0, 1, 0], 30) @ rotation([1, 0, 0], 20)
CENTER = np.array([0.1, -0.05, 1.6])
X, Y, NORMAL = R[:, 0], R[:, 1], R[:, 2]


def panel_points(n=400, seed=0, clutter=0):
    rng = np.random.default_rng(seed)
    uv = rng.uniform([-0.2, -0.15], [0.2, 0.15], size=(n, 2))
    pts = CENTER + uv[:, :1] * X + uv[:, 1:] * Y
    if clutter:  # points of another surface 5 cm behind (a mask leaking onto the cabinet body)
        pts = np.vstack([pts, CENTER + 0.05 * NORMAL + rng.uniform(-0.1, 0.1, (clutter, 2)) @ np.stack([X, Y])])
    return pts


def tilted(axis, deg, about):
    return rotation(about, deg) @ axis


def test_part_frame_finds_the_panel_plane_and_edges_despite_clutter():
    frame = part_frame(panel_points(clutter=60), RefineConfig(), np.random.default_rng(0))
    assert axis_angle_deg(frame.normal, NORMAL) < 1.0
    errs = sorted(min(axis_angle_deg(e, d) for e in frame.edges) for d in (X, Y))
    assert errs[-1] < 2.0
    assert np.allclose(sorted(frame.half_sizes), [0.15, 0.2], atol=0.01)


def test_a_revolute_axis_off_by_25_degrees_snaps_to_the_hinge_edge_and_the_origin_to_that_edge():
    frame = part_frame(panel_points(), RefineConfig(), np.random.default_rng(0))
    hinge_point = CENTER - 0.2 * X  # the panel's left edge, along Y
    head_axis = tilted(Y, 25, NORMAL + X)
    head_origin = hinge_point + 0.08 * X + 0.05 * NORMAL  # 9 cm off the hinge line
    axis, origin = refine_joint(REVOLUTE, head_axis, head_origin, frame)
    assert axis_angle_deg(axis, Y) < 2.0
    assert axis @ head_axis > 0  # the head's sign is kept
    assert point_line_distance(origin, hinge_point, Y) < 0.01
    # the head's own axis fails OPD's 10 degree test; the refined one passes
    assert axis_angle_deg(head_axis, Y) > 10


def test_a_revolute_axis_never_becomes_the_panel_normal_but_a_prismatic_one_does():
    frame = part_frame(panel_points(), RefineConfig(), np.random.default_rng(0))
    near_normal = tilted(NORMAL, 20, X)
    prismatic, _ = refine_joint(PRISMATIC, near_normal, CENTER, frame)
    revolute, _ = refine_joint(REVOLUTE, near_normal, CENTER, frame)
    assert axis_angle_deg(prismatic, NORMAL) < 1.0
    assert axis_angle_deg(revolute, NORMAL) > 80


def test_fixed_parts_and_disabled_refinement_keep_the_head_outputs():
    frame = part_frame(panel_points(), RefineConfig(), np.random.default_rng(0))
    axis, origin = tilted(Y, 25, X), CENTER + 0.3
    assert np.array_equal(refine_joint(FIXED, axis, origin, frame)[0], axis)
    det = {"masks": np.ones((1, 4, 4), bool), "axis": axis[None], "origin": origin[None],
           "motion_type": np.array([REVOLUTE])}
    out = refine_detections(det, np.ones((4, 4)), np.eye(3), RefineConfig(enabled=False))
    assert np.array_equal(out["axis"], det["axis"]) and np.array_equal(out["axis_head"], det["axis"])


def handle_points(at, n=30, seed=2, standoff=0.035):
    """A knob's points ``standoff`` m in front of the panel (toward the camera) at panel coordinates ``at``."""
    rng = np.random.default_rng(seed)
    uv = np.asarray(at) + rng.uniform(-0.01, 0.01, size=(n, 2))
    toward = -NORMAL if NORMAL @ CENTER > 0 else NORMAL
    return CENTER + uv[:, :1] * X + uv[:, 1:] * Y + standoff * toward


@pytest.mark.parametrize("head_axis", [tilted(X, 25, NORMAL + Y), tilted(Y, 25, NORMAL + X)])
def test_a_handle_by_the_right_edge_puts_the_hinge_on_the_left_edge_whatever_the_head_says(head_axis):
    frame = part_frame(np.vstack([panel_points(), handle_points([0.14, 0.0])]), RefineConfig(), np.random.default_rng(0))
    assert frame.handle is not None and abs(frame.handle[np.argmax(np.abs(frame.handle))]) > 0.6
    head_origin = CENTER + 0.19 * X  # by the handle: the head's origin side is overruled too
    axis, origin = refine_joint(REVOLUTE, head_axis, head_origin, frame)
    assert axis_angle_deg(axis, Y) < 2.0
    assert point_line_distance(origin, CENTER - 0.2 * X, Y) < 0.01
    # without the handle rule the head's wrong edge (or side) stands
    plain = RefineConfig(handle_hinge=False)
    axis_plain, origin_plain = refine_joint(REVOLUTE, head_axis, head_origin, frame, plain)
    assert axis_angle_deg(axis_plain, Y) > 80 or point_line_distance(origin_plain, CENTER - 0.2 * X, Y) > 0.1


def test_a_centred_handle_or_one_on_the_rim_leaves_the_hinge_to_the_head():
    head_axis = tilted(X, 25, NORMAL + Y)
    for at in ([0.02, 0.01], [0.195, 0.0]):  # the middle of the panel; its outermost 2.5% (not inside 0.8)
        frame = part_frame(np.vstack([panel_points(), handle_points(at)]), RefineConfig(), np.random.default_rng(0))
        axis, _ = refine_joint(REVOLUTE, head_axis, CENTER, frame)
        assert axis_angle_deg(axis, X) < 2.0


def test_a_flush_handle_is_found_by_its_colour_and_prismatic_parts_ignore_handles():
    pts = np.vstack([panel_points(), handle_points([0.0, 0.11], standoff=0.0)])  # by the top edge, flush
    colors = np.vstack([np.full((400, 3), 0.7), np.full((30, 3), 0.2)])
    colour = RefineConfig(handle_color=0.2)
    assert part_frame(pts, colour, np.random.default_rng(0)).handle is None  # depth alone: nothing
    frame = part_frame(pts, colour, np.random.default_rng(0), colors)
    axis, origin = refine_joint(REVOLUTE, tilted(Y, 25, NORMAL + X), CENTER, frame, colour)
    assert axis_angle_deg(axis, X) < 2.0  # a flap door: hinged along the bottom edge
    assert point_line_distance(origin, CENTER - 0.15 * Y, X) < 0.01
    assert part_frame(pts, RefineConfig(), np.random.default_rng(0), colors).handle is None  # the default: depth only
    prismatic, _ = refine_joint(PRISMATIC, tilted(NORMAL, 20, X), CENTER, frame)
    assert axis_angle_deg(prismatic, NORMAL) < 1.0


def render_panel_depth(size=64, f=120.0):
    """Depth image (size, size) of the panel (ray-plane intersection) and its mask; 10 m elsewhere."""
    k = np.array([[f, 0, size / 2], [0, f, size / 2], [0, 0, 1.0]])
    cols, rows = np.meshgrid(np.arange(size) + 0.5, np.arange(size) + 0.5)
    rays = np.stack([(cols - k[0, 2]) / f, (rows - k[1, 2]) / f, np.ones_like(cols)], -1)
    t = (CENTER @ NORMAL) / (rays @ NORMAL)
    pts = rays * t[..., None]
    local = (pts - CENTER) @ np.stack([X, Y], 1)
    mask = (np.abs(local[..., 0]) < 0.2) & (np.abs(local[..., 1]) < 0.15)
    return np.where(mask, t, 10.0), mask, k


def test_refine_detections_on_a_depth_image_is_deterministic_and_snaps_every_detection():
    depth, mask, k = render_panel_depth()
    assert mask.sum() > 200
    det = {"masks": np.stack([mask, mask]), "axis": np.stack([tilted(Y, 25, X), tilted(NORMAL, 20, Y)]),
           "origin": np.stack([CENTER, CENTER]), "motion_type": np.array([REVOLUTE, PRISMATIC])}
    a, b = refine_detections(det, depth, k), refine_detections(det, depth, k)
    assert np.array_equal(a["axis"], b["axis"]) and np.array_equal(a["origin"], b["origin"])
    assert axis_angle_deg(a["axis"][0], Y) < 3.0
    assert axis_angle_deg(a["axis"][1], NORMAL) < 3.0
    assert np.array_equal(a["axis_head"], det["axis"])


def test_too_few_depth_points_keep_the_head_outputs():
    depth, mask, k = render_panel_depth()
    tiny = np.zeros_like(mask)
    tiny[tuple(np.argwhere(mask)[:5].T)] = True
    det = {"masks": tiny[None], "axis": tilted(Y, 25, X)[None], "origin": CENTER[None],
           "motion_type": np.array([REVOLUTE])}
    out = refine_detections(det, depth, k)
    assert np.array_equal(out["axis"], det["axis"])


@pytest.mark.parametrize("far", [4.5, 9.0])
def test_points_beyond_max_depth_are_not_part_points(far):
    pts = np.vstack([panel_points(60), np.full((200, 3), [0.0, 0.0, far]) + np.random.default_rng(1).normal(0, 0.3, (200, 3))])
    frame = part_frame(pts, RefineConfig(max_depth=4.0), np.random.default_rng(0))
    assert axis_angle_deg(frame.normal, NORMAL) < 1.0


def test_the_model_clamps_depth_beyond_max_depth():
    import torch

    from perception.detector.config import DetectorConfig
    from perception.detector.model import PartDetector

    cfg = DetectorConfig(image_size=64, anchor_scale=4.0, fpn_channels=32, box_head_dim=64, mask_head_channels=32,
                         motion_hidden=64, score_threshold=0.0)
    assert cfg.in_channels == 4
    with torch.random.fork_rng():
        torch.manual_seed(0)
        model = PartDetector(cfg).eval()
    depth, mask, _ = render_panel_depth()
    images = torch.cat([torch.full((1, 3, 64, 64), 0.5), torch.from_numpy(depth)[None, None].float() * cfg.depth_scale], 1)
    far, near = images.clone(), images.clone()
    far[:, 3][torch.from_numpy(~mask)[None]] = 40.0  # 80 m: clamped to max_depth like the 10 m far plane
    near[:, 3][torch.from_numpy(~mask)[None]] = 1.0  # 2 m: inside max_depth, seen as it is
    with torch.no_grad():
        a, b, c = model(images)[0], model(far)[0], model(near)[0]
    assert torch.equal(a["scores"], b["scores"])
    assert not torch.equal(a["scores"], c["scores"])


class FixedDetector:
    """Stands in for a trained ``PartDetector``: one revolute detection on the panel, axis 25 deg off."""

    def __init__(self, mask):
        import torch

        from perception.detector.config import DetectorConfig

        self.config, self.mask = DetectorConfig(image_size=64), torch.from_numpy(mask)
        self.axis = torch.tensor(tilted(Y, 25, X), dtype=torch.float32)

    def eval(self):
        return self

    def check_images(self, images):
        pass

    def __call__(self, images):
        import torch

        rows, cols = torch.nonzero(self.mask, as_tuple=True)
        box = torch.tensor([[cols.min(), rows.min(), cols.max() + 1, rows.max() + 1]], dtype=torch.float32)
        logits = torch.tensor([[0.0, 8.0, 0.0]])
        return [{"boxes": box, "labels": torch.tensor([2]), "scores": torch.tensor([0.9]),
                 "masks": self.mask[None, None].float(), "type_logits": logits, "axis": self.axis[None],
                 "origin_params": torch.tensor([[0.0, 0.0, float(np.log(CENTER[2]))]])} for _ in images]


def test_predictor_refines_each_sample_on_the_depth_before_the_axis_noise():
    import torch

    from perception.detector.config import NoiseConfig
    from perception.detector.predict import Predictor

    depth, mask, k = render_panel_depth()
    images = torch.zeros(1, 4, 64, 64)
    quiet = NoiseConfig(score_threshold=0.0, class_epsilon=0.0, axis_std_deg=0.0, origin_std=0.0)
    refined = Predictor(FixedDetector(mask), k, quiet).predict(images, 2, np.random.default_rng(0), depth=depth[None])
    plain = Predictor(FixedDetector(mask), k, quiet).predict(images, 1, np.random.default_rng(0))
    assert axis_angle_deg(plain[0][0]["axis"][0], Y) > 20
    for s in refined[0]:
        assert axis_angle_deg(s["axis"][0], Y) < 3.0
        assert axis_angle_deg(s["axis_head"][0], Y) > 20
    noisy = NoiseConfig(score_threshold=0.0, class_epsilon=0.0, axis_std_deg=5.0, origin_std=0.0)
    jittered = Predictor(FixedDetector(mask), k, noisy).predict(images, 8, np.random.default_rng(1), depth=depth[None])
    errors = [axis_angle_deg(s["axis"][0], Y) for s in jittered[0]]
    assert 0.5 < np.mean(errors) < 12  # the noise is applied after the snap, around the refined axis
