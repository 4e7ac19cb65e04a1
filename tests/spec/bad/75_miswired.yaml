# expect: 75_miswired.yaml:8: node 'render': input 'select' takes chosen sections, but node 'track' (op track) gives tracks; wire a node that gives chosen sections
mcflow: 1
nodes:
  source: {op: synthetic}
  camera: {op: camera, inputs: {frames: source}}
  track: {op: track, inputs: {frames: source, camera: camera}}
  depth: {op: depth, inputs: {track: track}}
  render: {op: render, inputs: {frames: source, select: track, track: track, depth: depth}}
