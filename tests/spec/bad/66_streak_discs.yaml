# expect (explain): 66_streak_discs.yaml:3: a streak would lay 68000 discs per px/frame of motion
mcflow: 1
style: {base: sketchy, streak: {duration: 1000, spacing: 0.25, secondary: 16}}
nodes:
  src: {op: synthetic}
  render: {op: render, inputs: {frames: src, select: sel, track: trk, depth: dep}}
  cam: {op: camera, inputs: {frames: src}}
  trk: {op: track, inputs: {frames: src, camera: cam}}
  dep: {op: depth, inputs: {track: trk}}
  trl: {op: trails, inputs: {track: trk}}
  sec: {op: sections, inputs: {trails: trl}}
  sel: {op: select, inputs: {sections: sec}}
