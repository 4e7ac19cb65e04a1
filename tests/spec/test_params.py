"""Op params at load time: every numeric param has a range, numbers as people write them, no NaN."""

from __future__ import annotations

import types
import typing
from pathlib import Path
from typing import Annotated, Any

import pytest

from mcflow.nodes import all_ops as load_ops
from mcflow.op import DEFAULT_INT, INT_LIMIT, Range, check_value, coerce, type_name
from mcflow.spec import SpecError, resolved_params
from mcflow import spec as _spec
from mcflow.nodes import all_ops


def parse_graph(text, **kw):
    """The spec's parse_graph over every registered op."""
    return _spec.parse_graph(text, ops=all_ops(), **kw)

from .wiring import PRODUCERS, wires  # noqa: E402

OPS = {name: op for name, op in load_ops().items() if op.module.startswith("mcflow.nodes.")}


def numbers_in(ann: Any):
    """(int or float, its Range or None) for every number an annotation holds, lists included."""
    origin = typing.get_origin(ann)
    if origin is typing.Annotated:
        base, *meta = typing.get_args(ann)
        rng = next((m for m in meta if isinstance(m, Range)), None)
        if base in (int, float):
            yield base, rng
        else:
            yield from numbers_in(base)
    elif ann in (int, float):
        yield ann, None
    elif origin in (typing.Union, types.UnionType, list, tuple, dict):
        for a in typing.get_args(ann):
            if a is not Ellipsis:
                yield from numbers_in(a)


NUMERIC = [(op.name, p.name, kind, rng) for op in OPS.values() for p in op.params.values()
           for kind, rng in numbers_in(p.annotation)]
TOP = [(o, p, k, r) for o, p, k, r in NUMERIC   # plain numbers (not list items) with a range
       if r is not None and typing.get_origin(OPS[o].params[p].annotation) is not list]


def test_the_ops_have_numeric_params():
    assert len(NUMERIC) >= 25


@pytest.mark.parametrize("op,param,kind,rng", NUMERIC, ids=[f"{o}.{p}" for o, p, _, _ in NUMERIC])
def test_every_numeric_op_param_declares_a_range(op, param, kind, rng):
    assert rng is not None, f"{op}.{param}: annotate it as Annotated[{kind.__name__}, Range(lo, hi)]"
    assert rng.lo is not None and rng.hi is not None and rng.lo < rng.hi
    if kind is int:
        assert float(rng.lo).is_integer() and float(rng.hi).is_integer()
        assert -INT_LIMIT <= rng.lo and rng.hi <= INT_LIMIT, "ints reach C code as 32-bit values"


@pytest.mark.parametrize("name", sorted(OPS))
def test_every_default_fits_its_annotation(name):
    for p in OPS[name].params.values():
        if not p.required and p.default is not None:
            assert check_value(p.default, p.annotation), f"{name}.{p.name} = {p.default!r}"


def graph_for(op_name: str, params: dict) -> str:
    """A graph of the op under test, ``n``, its inputs wired to producers of their kinds."""
    op = OPS[op_name]
    required = {p.name: "x.mp4" for p in op.params.values() if p.required}
    body = ", ".join(f"{k}: {v}" for k, v in {**required, **params}.items())
    return f"mcflow: 1\nnodes:\n{PRODUCERS}  n: {{op: {op_name}, inputs: {wires(op_name)}, params: {{{body}}}}}\n"


def load_error(text: str, tmp_path: Path) -> str:
    with pytest.raises(SpecError) as info:
        parse_graph(text, file="g.yaml", path=tmp_path / "g.yaml")
    msg = str(info.value)
    assert "\n" not in msg
    return msg


@pytest.mark.parametrize("op,param,kind,rng", TOP, ids=[f"{o}.{p}" for o, p, _, _ in TOP])
def test_values_outside_the_range_are_refused_with_it(op, param, kind, rng, tmp_path):
    span = rng.hi - rng.lo
    for bad in (rng.hi + max(span, 1), rng.lo - max(span, 1)):
        bad = int(bad) if kind is int else float(bad)
        msg = load_error(graph_for(op, {param: bad}), tmp_path)
        assert f"node 'n': param '{param}' must be {kind.__name__} {rng}" in msg, msg
        assert f"got {bad!r}" in msg
    for good in (rng.lo, rng.hi):
        parse_graph(graph_for(op, {param: good}), file="g.yaml", path=tmp_path / "g.yaml")


@pytest.mark.parametrize("op,param,kind,rng", NUMERIC, ids=[f"{o}.{p}" for o, p, _, _ in NUMERIC])
@pytest.mark.parametrize("text", [".nan", ".inf", "-.inf"])
def test_nan_and_infinity_are_refused_for_every_numeric_param(op, param, kind, rng, text, tmp_path):
    value = f"[{text}, 0, 0]" if typing.get_origin(OPS[op].params[param].annotation) is list else text
    msg = load_error(graph_for(op, {param: value}), tmp_path)
    assert f"param '{param}' must be" in msg


def test_the_message_of_the_issue(tmp_path):
    msg = load_error("mcflow: 1\nnodes:\n  s: {op: synthetic, params: {frames: 1000000000000}}\n", tmp_path)
    assert msg == "g.yaml:3: node 's': param 'frames' must be int in [1, 100000], got 1000000000000"


@pytest.mark.parametrize("params, needle", [
    ("{fps: 0}", "param 'fps' must be float in [0.1, 1000], got 0"),
    ("{width: -64}", "param 'width' must be int in [32, 4096], got -64"),
    ("{frames: 12.5}", "param 'frames' must be int in [1, 100000], got 12.5; write a whole number"),
    ("{seed: 1e400}", "param 'seed' must be int in [0, 2147483647], got inf; NaN and infinity are not accepted"),
    ("{frames: 99999999999999999999999999}", "got 99999999999999999999999999"),
    ("{frames: true}", "param 'frames' must be int in [1, 100000], got True"),
    ("{lighting: 1}", "param 'lighting' must be float in [-0.99, 0.99], got 1"),
])
def test_bad_synthetic_params(params, needle, tmp_path):
    assert needle in load_error(f"mcflow: 1\nnodes:\n  s: {{op: synthetic, params: {params}}}\n", tmp_path)


def test_a_bare_int_param_is_bounded_by_type():
    ann = int
    assert check_value(INT_LIMIT, ann) and not check_value(INT_LIMIT + 1, ann) and not check_value(-10**40, ann)
    assert str(DEFAULT_INT) == f"in [-{INT_LIMIT}, {INT_LIMIT}]"
    assert check_value(1e3, ann) and coerce(1e3, ann) == 1000 and type(coerce(1e3, ann)) is int
    assert not check_value(float("nan"), float) and not check_value(float("inf"), float)
    assert not check_value(10**400, float), "an int too large for a float is not a float"
    assert type_name(Annotated[int, Range(0, 2**31 - 1)]) == "int in [0, 2147483647]"
    assert str(Range(1 / 64, 1000)) == "in [0.015625, 1000]"


def test_numbers_as_people_write_them_load_as_the_numbers(tmp_path):
    text = ("mcflow: 1\nnodes:\n"
            "  s: {op: synthetic, params: {frames: 1e3, width: 6.4E2, height: +360, seed: 1_000, fps: .5e2,"
            " noise: -0, lighting: -.5}}\n")
    g = parse_graph(text, file="g.yaml", path=tmp_path / "g.yaml")
    p = resolved_params(g.op("s"), g.nodes["s"])
    got = [p[k] for k in ("frames", "width", "height", "seed", "fps", "lighting")]
    assert got == [1000, 640, 360, 1000, 50.0, -0.5]
    assert all(type(p[k]) is int for k in ("frames", "width", "height", "seed"))


def test_an_integral_float_hashes_like_the_int(tmp_path, store):
    from mcflow.engine.run import Runner

    def key(frames: str) -> str:
        g = parse_graph(f"mcflow: 1\nnodes:\n  s: {{op: solid, params: {{frames: {frames}, width: 8, height: 6}}}}\n",
                        file="g.yaml", path=tmp_path / "g.yaml")
        return Runner(g, store).plan("s", {}).key

    assert key("1e3") == key("1000") == key("1000.0") == key("1_000")
    assert key("1e3") != key("1001")


def test_set_values_are_read_the_same_way(tmp_path):
    text = "mcflow: 1\nnodes:\n  s: {op: synthetic}\n"
    g = parse_graph(text, file="g.yaml", path=tmp_path / "g.yaml", overrides=["s.frames=1e2", "s.noise=.5"])
    assert g.nodes["s"].params == {"frames": 100.0, "noise": 0.5}
    assert resolved_params(g.op("s"), g.nodes["s"])["frames"] == 100
    with pytest.raises(SpecError) as info:
        parse_graph(text, file="g.yaml", path=tmp_path / "g.yaml", overrides=["s.frames=1e12"])
    assert str(info.value) == ("--set s.frames=1e12: node 's': param 'frames' must be int in [1, 100000], "
                               "got 1000000000000.0")


def test_keyframed_node_params_take_whole_float_frames(tmp_path):
    text = (f"mcflow: 1\nnodes:\n{PRODUCERS}  r: {{op: render, inputs: {wires('render')},"
            " params: {opacity: [{frame: 0, value: 0.5}, {frame: 1e1, value: 1}]}}\n")
    g = parse_graph(text, file="g.yaml", path=tmp_path / "g.yaml")
    kf = resolved_params(g.op("r"), g.nodes["r"])["opacity"]
    assert [k["frame"] for k in kf] == [0, 10] and type(kf[1]["frame"]) is int and kf[1]["value"] == 1.0


def test_paths_cannot_hold_nul_bytes(tmp_path):
    msg = load_error('mcflow: 1\nnodes:\n  v: {op: read_video, params: {path: "a\\0b.mp4"}}\n', tmp_path)
    assert "param 'path' must be path" in msg


def test_a_long_chain_of_nodes_sorts_without_recursion(tmp_path):
    lines = ["mcflow: 1", "nodes:", "  n0: {op: solid}"]
    lines += [f"  n{i}: {{op: composite, inputs: {{frames: n{i - 1}, layer: n0}}}}" for i in range(1, 999)]
    g = parse_graph("\n".join(lines) + "\n", file="g.yaml", path=tmp_path / "g.yaml")
    assert g.order[0] == "n0" and g.order[-1] == "n998" and len(g.order) == 999


def test_wires_are_checked_by_kind_a_subclass_fits_its_base():
    from mcflow.nodes.kinds import SynthFrames, Tracks
    from mcflow.op import Frames, Input, Op, wire_error

    def op(gives, per_frame=False):
        return Op("p", lambda: None, (), {}, per_frame=per_frame, output=gives)

    frames_in, synth_in = Input("frames", "frames"), Input("source", "value", takes=SynthFrames)
    assert wire_error(frames_in, op(SynthFrames)) is None          # synthetic frames are frames
    assert wire_error(synth_in, op(Frames)) == ("synthetic frames", "frames")
    assert wire_error(frames_in, op(None, per_frame=True)) is None  # a per-frame op gives frames
    assert wire_error(Input("track", "value", takes=Tracks), op(None)) is None  # undeclared: not checked
    assert wire_error(Input("x", "value"), op(Tracks)) is None
