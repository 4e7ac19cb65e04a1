# expect: 06_missing_param.yaml:4: node 'src': missing param 'path' (path) for op 'read_video'
mcflow: 1
nodes:
  src: {op: read_video}
