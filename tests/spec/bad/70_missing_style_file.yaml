# expect (explain): 70_missing_style_file.yaml:3: style file
mcflow: 1
style: no_such_dir/mine.yaml
nodes:
  source: {op: solid}
