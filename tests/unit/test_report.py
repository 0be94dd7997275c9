"""pipeline/report.py: the run's page from a fake summary and stage folders (no rendering, no training)."""
from __future__ import annotations

import json
import re
import struct
import zlib
from pathlib import Path

from pipeline.report import write_report


def tiny_png(path: Path) -> Path:
    """A valid 1 x 1 grey PNG."""
    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    ihdr = struct.pack(">IIBBBBB", 1, 1, 8, 0, 0, 0, 0)
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(b"\x00\x80"))
                     + chunk(b"IEND", b""))
    return path


def fake_run(root: Path) -> dict:
    names = ["render", "train_detector", "collect_interactions", "train_affordance", "belief", "plan"]
    folders = {n: root / f"{n}_abc" for n in names}
    for f in folders.values():
        f.mkdir(parents=True)
    manifest = {"frames": 12, "objects": ["drawers_0", "drawers_1"], "shards": [{"interactions": 40}]}
    results = {"render": {"manifest": manifest}, "collect_interactions": {"manifest": manifest},
               "train_detector": {"step": 120, "losses": {"119": 2.5, "120": 2.25}, "checkpoint": "x/step_0000120.pt"},
               "train_affordance": {"step": 60, "losses": {"60": 0.5}, "checkpoint": "y/step_0000060.pt"},
               "belief": {"objects": [{"particles": 20, "links": 3}]},
               "plan": {"episodes": 2, "mean": -1.0, "stderr": 0.5, "success_rate": 0.5, "mean_steps": 3.0}}
    eval_dir = folders["train_detector"] / "eval" / "step_0000120_det_heldout"
    eval_dir.mkdir(parents=True)
    (eval_dir / "metrics.json").write_text(json.dumps({"heldout": {"PDet": 0.5, "M": 0.4, "MA": 0.3, "MAO": 0.2}}))
    tiny_png(folders["belief"] / "belief_000.png")
    for e in (0, 1):
        tiny_png(folders["plan"] / f"episode_{e}.png")
    episodes = [{"episode": 0, "object": "drawers_100000", "target": "link_1", "actions": [["PullH:1", 0.1, 0.2]],
                 "success": True, "loss": None, "discounted_return": 9.5, "fingerprint": "f"},
                {"episode": 1, "object": "drawers_100001", "target": "link_0", "actions": [["OpenDoor:0", 1.0]],
                 "success": False, "loss": "wrong_open", "discounted_return": -2.0, "fingerprint": "f"},
                {"episode": 1, "success": True, "fingerprint": "an older config"}]  # not this run's
    (folders["plan"] / "episodes.jsonl").write_text("".join(json.dumps(r) + "\n" for r in episodes))
    (folders["plan"] / "results.json").write_text(json.dumps({"fingerprint": "f", "episodes": 2}))
    stages = {n: {"seconds": 1.5, "reused": n == "render", "out_dir": str(folders[n]), "result": results[n]}
              for n in names}
    return {"task": "open_drawer", "planner": "strug", "stages": stages, "report": str(root / "report.html")}


def test_report_is_self_contained_and_names_stages_and_outcomes(tmp_path):
    summary = fake_run(tmp_path)
    page = write_report(summary, Path(summary["report"])).read_text()
    sources = re.findall(r'src="([^"]*)"', page)
    assert len(sources) == 3 and all(s.startswith("data:image/png;base64,") for s in sources)
    assert "http" not in page and "href=" not in page and "<link" not in page
    for name in summary["stages"]:
        assert f"<td>{name}</td>" in page
    assert "<td>reused (ran 1.5 s)</td>" in page and "<td>1.5 s</td>" in page and "12 frames of 2 objects" in page
    assert "120 steps, final loss 2.250" in page and "0.500" in page  # the detector's eval metrics
    assert "Affordance: not evaluated" in page
    assert "success" in page and "lost: wrong_open" in page and "PullH:1(0.1, 0.2)" in page
    assert re.findall(r'<td class="(ok|lost)">', page) == ["ok", "lost"]  # this run's records, one per episode
    assert "episode 1: lost: wrong_open</figcaption>" in page  # the strip's caption


def test_report_of_a_run_with_the_shipped_detector_shows_its_held_out_and_real_scores(tmp_path):
    summary = fake_run(tmp_path)
    for name in ("render", "train_detector"):
        del summary["stages"][name]
    folder = tmp_path / "eval_detector_abc"
    folder.mkdir()
    metrics = {"heldout": {"PDet": 0.81, "M": 0.8, "MA": 0.71, "MAO": 0.7},
               "real": {"pooled": {"PDet": 0.66, "M": 0.6, "MA": 0.55, "MAO": 0.5},
                        "40147": {"PDet": 0.66, "M": 0.6, "MA": 0.55, "MAO": 0.5}}}
    (folder / "metrics.json").write_text(json.dumps(metrics))
    tiny_png(folder / "predictions_real.png")
    summary["stages"]["eval_detector"] = {"seconds": 2.0, "reused": False, "out_dir": str(folder), "result": metrics}
    card = tmp_path / "detector_r18_small.json"
    card.write_text(json.dumps({"command": "python -m pipeline.export_detector checkpoint=c out=o"}))
    summary["detector"] = {"checkpoint": str(card.with_suffix(".pt")), "sha256": "0123456789abcdef"}
    page = write_report(summary, Path(summary["report"])).read_text()
    assert "held-out PDet 0.810, MA 0.710; real PDet 0.660, MA 0.550" in page  # the stage row
    assert "<td>real 40147</td><td>0.660</td>" in page and "<td>held-out</td><td>0.810</td>" in page
    assert "the shipped checkpoint" in page and "0123456789ab" in page and "pipeline.export_detector" in page
    assert "detector: truth | detections, real</figcaption>" in page
