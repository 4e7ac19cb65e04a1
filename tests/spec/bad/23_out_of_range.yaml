# expect: 23_out_of_range.yaml:6: node 'render': param 'opacity' must be float in [0, 1], got 2 (keyframe at frame 9)
mcflow: 1
nodes:
  source: {op: synthetic}
  truth: {op: synthetic_truth, inputs: {source: source}}
  render: {op: render, inputs: {frames: source, select: sel, track: trk, depth: dep}, params: {opacity: [{frame: 0, value: 0.5}, {frame: 9, value: 2}]}}
  cam: {op: camera, inputs: {frames: source}}
  trk: {op: track, inputs: {frames: source, camera: cam}}
  dep: {op: depth, inputs: {track: trk}}
  trl: {op: trails, inputs: {track: trk}}
  sec: {op: sections, inputs: {trails: trl}}
  sel: {op: select, inputs: {sections: sec}}
