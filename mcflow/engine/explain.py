"""``mcflow explain``: which nodes would recompute, and why, without running."""

from __future__ import annotations

from dataclasses import dataclass, field

from .. import keyframes
from .run import Runner, RunError
from .store import CorruptEntry
from .worker import load_value


@dataclass
class Verdict:
    name: str
    status: str  # "cached" | "dirty" | "partial"
    reasons: list[str] = field(default_factory=list)
    frames: list[tuple[int, int]] = field(default_factory=list)
    total_frames: int | None = None

    def line(self) -> str:
        if self.status == "cached":
            return f"  {self.name}: cached"
        head = f"  {self.name}: recompute"
        if self.frames and self.total_frames:
            n = sum(b - a + 1 for a, b in self.frames)
            head += f" frames {keyframes.format_ranges(self.frames)} ({n} of {self.total_frames})"
        return head + "".join(f"\n      - {r}" for r in self.reasons)


def _diff(old, new, prefix: str) -> list[str]:
    out = []
    for k in sorted(set(old) | set(new)):
        if old.get(k) != new.get(k):
            o, n = old.get(k), new.get(k)
            if isinstance(o, dict) and isinstance(n, dict):
                out += _diff(o, n, f"{prefix}{k}.")
            elif keyframes.is_keyframes(o) or keyframes.is_keyframes(n):
                out.append(f"{prefix}{k} changed (keyframes)")
            else:
                out.append(f"{prefix}{k} changed: {o!r} -> {n!r}")
    return out


def explain(runner: Runner) -> list[Verdict]:
    """A verdict per node, in run order."""
    manifest = (runner.store.get_json("runs", runner.manifest_name()) or {}).get("nodes", {})
    known: dict[str, str] = {}
    verdicts = []
    for name in runner.graph.order:
        spec = runner.graph.nodes[name]
        op = runner.op_of(name)
        old = manifest.get(name)
        v = Verdict(name, "dirty")
        unknown = [k for k, src in spec.inputs.items() if src not in known]
        if unknown:
            v.reasons = [f"input '{k}' ({spec.inputs[k]}) will be recomputed; if its output comes out "
                         f"unchanged this node stays cached" for k in unknown]
            if op.per_frame and old and old.get("frames"):
                v.total_frames = old["frames"]
                v.frames = [(0, old["frames"] - 1)]
            verdicts.append(v)
            continue
        try:
            planned = runner.plan(name, known, values=lambda n: load_value(runner.store, known[n]))
        except (CorruptEntry, FileNotFoundError) as e:
            v.reasons = [f"cannot read a cached input ({e})"]
            verdicts.append(v)
            continue
        except RunError as e:
            v.reasons = [str(e)]
            verdicts.append(v)
            continue
        rec = planned.record
        if rec is not None and (not op.sink or runner.outputs_intact(rec)) and runner.reads_intact(rec):
            known[name] = rec.data
            verdicts.append(Verdict(name, "cached"))
            continue
        reasons = []
        if rec is not None and op.sink and not runner.outputs_intact(rec):
            reasons.append("its output file is missing or was changed")
        if rec is not None and not runner.reads_intact(rec):
            changed = [p for p, h in rec.extra["reads"].items() if runner.content_of(p) != h]
            reasons.append(f"a file it read changed: {', '.join(changed)}")
        if old is None:
            reasons.append("not run before in this cache")
        else:
            if old.get("code") != runner.base(op)[2:]:
                reasons.append(f"the code of op '{op.name}' changed")
            reasons += _diff(old.get("params", {}), planned.params, "param ")
            reasons += _diff(old.get("style", {}), planned.style, "style.")
            for k, src in spec.inputs.items():
                if old.get("inputs", {}).get(k) != known[src]:
                    reasons.append(f"input '{k}' ({src}) changed")
        if op.per_frame:
            missing = [t for t, k in enumerate(planned.frame_keys) if runner.store.get_record(k) is None]
            v.total_frames = len(planned.frame_keys)
            v.frames = keyframes.frame_ranges(missing)
            v.status = "partial" if len(missing) < v.total_frames else "dirty"
            if not missing:
                reasons = ["only the index of its frames is missing; no frame recomputes"]
        if not reasons:
            reasons.append("its cache entry is missing (cleaned or never stored)")
        v.reasons = reasons
        verdicts.append(v)
    return verdicts
