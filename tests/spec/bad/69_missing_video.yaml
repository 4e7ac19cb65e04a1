# expect: node 'source': param 'path': file not found: no_such_clip.mp4
mcflow: 1
nodes:
  source: {op: read_video, params: {path: no_such_clip.mp4}}
