"""The main job's report page: one self-contained HTML file (every picture embedded as a base64 PNG).

``write_report(summary, path)`` reads what ``pipeline.run`` left in each stage's folder (``out_dir`` of
``summary["stages"][name]``): the manifests, the training results, any ``eval/*/metrics.json`` written next
to a training run by ``pipeline.eval_detector`` / ``pipeline.eval_affordance``, the belief pictures
``belief_*.png``, and the plan's ``episodes.jsonl`` and ``episode_<e>.png`` strips. It runs nothing.
"""
from __future__ import annotations

import base64
import html
import json
from pathlib import Path
from typing import Any

from pipeline.files import write_text_atomic

DETECTOR_KEYS = ("PDet", "M", "MA", "MAO")
AFFORDANCE_KEYS = ("top5_success", "random_success", "pr_auc")


def _e(value: Any) -> str:
    return html.escape(str(value))


def _img(path: Path, alt: str) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return (f'<figure><img alt="{_e(alt)}" src="data:image/png;base64,{data}">'
            f'<figcaption>{_e(alt)}</figcaption></figure>')


def _read_json(path: Path) -> dict | None:
    return json.loads(path.read_text()) if path.is_file() else None


def _last_loss(result: dict) -> str:
    losses = result.get("losses") or {}
    if not losses:
        return ""
    step = max(losses, key=int)
    return f", final loss {float(losses[step]):.3f}"


def _made(name: str, result: dict, folder: Path) -> str:
    """One line on what stage ``name`` produced (from its result, else its folder's files)."""
    if name in ("render", "render_heldout", "collect_interactions"):
        m = result.get("manifest") or _read_json(folder / "manifest.json") or {}
        shards = m.get("shards", [])
        made = f"{m.get('frames', '?')} frames of {len(m.get('objects', []))} objects in {len(shards)} shard(s)"
        if name == "collect_interactions":
            made = f"{sum(s.get('interactions', 0) for s in shards)} pulls; " + made
        return made
    if name in ("train_detector", "train_affordance"):
        checkpoint = Path(str(result.get("checkpoint"))).name
        return f"{result.get('step', '?')} steps{_last_loss(result)}; checkpoint {checkpoint}"
    if name == "eval_detector":
        parts = [f"{label} PDet {m['PDet']:.3f}, MA {m['MA']:.3f}" for label, m in
                 (("held-out", result.get("heldout")), ("real", (result.get("real") or {}).get("pooled"))) if m]
        return "; ".join(parts)
    if name in ("belief", "belief_real"):
        objects = result.get("objects", [])
        parts = ", ".join(f"{o.get('particles')} particles / {o.get('links')} links" for o in objects[:3])
        return f"{len(objects)} belief files" + (f" ({parts}{', ...' if len(objects) > 3 else ''})" if parts else "")
    if name == "plan":
        r = result
        if "mean" not in r:
            return ""
        return (f"{r.get('episodes')} episodes: return {r['mean']:.2f} \u00b1 {r.get('stderr', 0):.2f}, "
                f"success {r.get('success_rate', 0):.2f}, steps {r.get('mean_steps', 0):.1f}")
    return ""


def _metrics(folder: Path, keys: tuple[str, ...], what: str, command: str, files: list[Path] | None = None) -> str:
    """A table of the held-out metrics ``files`` (default: those under ``folder/eval/``; real objects each and
    pooled where scored), or a "not evaluated" line."""
    files = sorted(folder.glob("eval/*/metrics.json")) if files is None else files
    if not files:
        return (f"<p>{_e(what)}: not evaluated by the run (<code>{_e(command)}</code> writes one under "
                f"{_e(folder / 'eval')}; the report of the next run shows it).</p>")
    rows = []
    for f in files:
        m = json.loads(f.read_text())
        splits = [("held-out", m.get("heldout", m))]
        if isinstance(m.get("real"), dict) and "pooled" in m["real"]:
            each = [k for k in m["real"] if not k.startswith("pooled")]
            splits += [(f"real {k}", m["real"][k]) for k in each if len(each) > 1]
            splits.append(("real, pooled" if len(each) > 1 else f"real {', '.join(each)}", m["real"]["pooled"]))
        for label, values in splits:
            cells = "".join(f"<td>{values[k]:.3f}</td>" if isinstance(values.get(k), (int, float)) else "<td></td>"
                            for k in keys)
            rows.append(f"<tr><td>{_e(f.parent.name)}</td><td>{_e(label)}</td>{cells}</tr>")
    head = "".join(f"<th>{_e(k)}</th>" for k in keys)
    return f"<p>{_e(what)}:</p><table><tr><th>eval</th><th>split</th>{head}</tr>{''.join(rows)}</table>"


def _episodes(folder: Path) -> list[dict]:
    """The plan's episode records of its final config (the last record per episode)."""
    log = folder / "episodes.jsonl"
    if not log.is_file():
        return []
    results = _read_json(folder / "results.json") or {}
    keep = results.get("fingerprint")
    records: dict[int, dict] = {}
    for line in log.read_text().splitlines():
        if line.strip():
            r = json.loads(line)
            if keep is None or r.get("fingerprint", keep) == keep:
                records[int(r["episode"])] = r
    n = results.get("episodes", len(records))
    return [records[e] for e in sorted(records) if e < n]


def _action(a: list) -> str:
    return str(a[0]) + (f"({', '.join(str(v) for v in a[1:])})" if len(a) > 1 else "")


def outcome(record: dict) -> str:
    """``success``, or ``lost: <loss reason>`` (robot/episode.py LOSS_REASONS)."""
    return "success" if record.get("success") else f"lost: {record.get('loss') or 'unknown'}"


def write_report(summary: dict, path: Path) -> Path:
    """Write the report of the run ``summary`` (pipeline.run's dict) to ``path``; returns ``path``."""
    stages = summary.get("stages", {})
    folders = {name: Path(rec.get("out_dir", "")) for name, rec in stages.items()}
    rows = []
    for name, rec in stages.items():
        took = f"{rec.get('seconds', 0):.1f} s"
        took = f"reused (ran {took})" if rec.get("reused") else took
        made = _made(name, rec.get("result") or {}, folders[name])
        rows.append(f"<tr><td>{_e(name)}</td><td>{took}</td><td>{_e(made)}</td>"
                    f"<td><code>{_e(folders[name].name)}</code></td></tr>")
    body = [f"<h1>pipeline.run: {_e(summary.get('planner'))} on {_e(summary.get('task'))}</h1>",
            f"<p>Output folder <code>{_e(path.parent)}</code>.</p>",
            "<h2>Stages</h2><table><tr><th>stage</th><th>time</th><th>made</th><th>folder</th></tr>"
            + "".join(rows) + "</table>"]
    body.append("<h2>Models</h2>")
    detector = summary.get("detector") or {}
    if detector.get("checkpoint"):
        card = Path(detector["checkpoint"]).with_suffix(".json")
        made = (_read_json(card) or {}).get("command", "")
        body.append(f"<p>Detector: the shipped checkpoint <code>{_e(detector['checkpoint'])}</code> (sha256 "
                    f"{_e(str(detector.get('sha256', ''))[:12])}); how it was made: <code>{_e(card.name)}</code>"
                    + (f", <code>{_e(made)}</code>" if made else "") + ".</p>")
    if "eval_detector" in folders:
        metrics = folders["eval_detector"] / "metrics.json"
        body.append(_metrics(folders["eval_detector"], DETECTOR_KEYS, "Detector on objects it never trained on",
                             "python -m pipeline.eval_detector", [metrics] if metrics.is_file() else []))
        body += [_img(p, f"detector: truth | detections, {p.stem.split('_', 1)[-1]}")
                 for p in sorted(folders["eval_detector"].glob("predictions_*.png"))]
    elif "train_detector" in folders:
        ckpt = (stages["train_detector"].get("result") or {}).get("checkpoint", "<ckpt>")
        body.append(_metrics(folders["train_detector"], DETECTOR_KEYS, "Detector",
                             f"python -m pipeline.eval_detector checkpoint={ckpt} dataset=<held-out render dir>"))
    if "train_affordance" in folders:
        ckpt = (stages["train_affordance"].get("result") or {}).get("checkpoint", "<ckpt>")
        body.append(_metrics(folders["train_affordance"], AFFORDANCE_KEYS, "Affordance",
                             f"python -m pipeline.eval_affordance checkpoint={ckpt}"))
    if "belief" in folders:
        body.append("<h2>Beliefs</h2>")
        pictures = [(b, p) for b in ("belief", "belief_real") if b in folders for p in sorted(folders[b].glob("belief_*.png"))]
        body += [_img(p, f"{b}/{p.name}") for b, p in pictures] or ["<p>No belief pictures.</p>"]
    if "plan" in folders:
        body.append("<h2>Episodes</h2>")
        records = _episodes(folders["plan"])
        rows = [f"<tr><td>{r['episode']}</td><td>{_e(r.get('object'))}</td><td>{_e(r.get('target'))}</td>"
                f"<td>{_e(', '.join(_action(a) for a in r.get('actions', [])) or '-')}</td>"
                f"<td class=\"{'ok' if r.get('success') else 'lost'}\">{_e(outcome(r))}</td>"
                f"<td>{r.get('discounted_return', 0):.2f}</td></tr>" for r in records]
        body.append("<table><tr><th>episode</th><th>object</th><th>target</th><th>actions</th><th>outcome</th>"
                    "<th>discounted return</th></tr>" + "".join(rows) + "</table>")
        for r in records:
            strip = folders["plan"] / f"episode_{r['episode']}.png"
            if strip.is_file():
                body.append(_img(strip, f"episode {r['episode']}: {outcome(r)}"))
    style = ("body{font-family:sans-serif;margin:2em;max-width:1400px}table{border-collapse:collapse;margin:1em 0}"
             "td,th{border:1px solid #ccc;padding:3px 8px;text-align:left;vertical-align:top}"
             "img{max-width:100%}.ok{color:#070}.lost{color:#a00}figure{margin:1em 0}")
    page = (f"<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>pipeline.run report</title>"
            f"<style>{style}</style></head><body>{''.join(body)}</body></html>\n")
    return write_text_atomic(Path(path), page.encode("ascii", "xmlcharrefreplace").decode("ascii"))  # any locale
