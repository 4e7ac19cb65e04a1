# expect: 68_missing_outlines.yaml:6: node 'track': param 'outlines': file not found: no_such_outlines.json
mcflow: 1
nodes:
  source: {op: synthetic, params: {frames: 3}}
  camera: {op: camera, inputs: {frames: source}}
  track: {op: track, inputs: {frames: source, camera: camera}, params: {outlines: no_such_outlines.json}}
