"""The picture of one judged episode: the camera's view before and after each action, and the belief."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from perception.belief.plot import draw_belief  # noqa: E402


def draw_episode(result, belief, path: Path, title: str) -> Path:
    """Write ``path`` (renders: before, then after each action that moved something, with the action and
    the base displacement) and ``<stem>_belief.png`` (the initial particles' joint axes over the cloud)."""
    frames = result.frames
    labels = ["before"]
    moved = [i for i, a in enumerate(result.actions) if a[0] not in ("Pick", "Place")]
    labels += [f"{i + 1}: {result.actions[i][0]}\nbase {result.base_displacements[i] * 100:.1f} cm" for i in moved]
    n = len(frames)
    fig, axes = plt.subplots(1, max(n, 1), figsize=(max(2.4 * n, 6.0), 3.4), squeeze=False)
    for ax, frame, label in zip(axes[0], frames, labels):
        ax.imshow(frame.rgb)
        ax.set_title(label, fontsize=8)
        ax.axis("off")
    steps = ", ".join(a[0] for a in result.actions)
    fig.suptitle(f"{title}\n{steps} -> return {result.discounted_return:.2f}", fontsize=9)
    fig.tight_layout(rect=(0, 0, 1, 0.8))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    draw_belief(belief, path.with_name(path.stem + "_belief.png"), frames[0].rgb if frames else None,
                f"initial belief: {belief.num_particles} particles, {belief.num_links} candidate links")
    return path
