"""Graphs for spec tests whose wires are of the right kinds (a wire of the wrong kind is refused
at load, before the params a test is about are looked at)."""

from __future__ import annotations

from mcflow.nodes import all_ops
from mcflow.nodes.kinds import Camera, Collisions, DepthCodes, Occlusion, Selection, Sections, SynthFrames, Trails, Tracks
from mcflow.op import Frames, takes

# a frames source `src` and one producer of every other kind, none of them run by a load
PRODUCERS = ("  src: {op: solid}\n"
             "  syn: {op: synthetic, params: {frames: 4, width: 32, height: 32}}\n"
             "  cam: {op: camera, inputs: {frames: syn}}\n"
             "  trk: {op: track, inputs: {frames: syn, camera: cam}}\n"
             "  dep: {op: depth, inputs: {track: trk}}\n"
             "  trl: {op: trails, inputs: {track: trk}}\n"
             "  sec: {op: sections, inputs: {trails: trl}}\n"
             "  sel: {op: select, inputs: {sections: sec}}\n"
             "  bg: {op: background, inputs: {frames: syn, track: trk}}\n"
             "  occ: {op: occlusion, inputs: {frames: syn, track: trk, background: bg}}\n"
             "  col: {op: collisions, inputs: {track: trk}}\n")
NODE_OF = {Frames: "src", SynthFrames: "syn", Camera: "cam", Tracks: "trk", DepthCodes: "dep", Trails: "trl",
           Sections: "sec", Selection: "sel", Occlusion: "occ", Collisions: "col"}


def wires(op_name: str) -> str:
    """``{input: producer, ...}`` for every input of ``op_name``."""
    op = all_ops()[op_name]
    return "{" + ", ".join(f"{i.name}: {NODE_OF.get(takes(i), 'src')}" for i in op.inputs) + "}"


# the cue renderer wired for real: `src` frames, the analysis chain for the rest
CUES = PRODUCERS + f"  r: {{op: render, inputs: {wires('render')}}}\n"
