# expect: node 'render': param 'opacity' must be float in [0, 1], got 'high'
mcflow: 1
nodes:
  src: {op: solid}
  syn: {op: synthetic}
  render: {op: render, inputs: {frames: src, select: sel, track: trk, depth: dep}, params: {opacity: high}}
  cam: {op: camera, inputs: {frames: syn}}
  trk: {op: track, inputs: {frames: syn, camera: cam}}
  dep: {op: depth, inputs: {track: trk}}
  trl: {op: trails, inputs: {track: trk}}
  sec: {op: sections, inputs: {trails: trl}}
  sel: {op: select, inputs: {sections: sec}}
