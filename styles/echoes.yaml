# echoes: futurist echoes of the whole feature rather than its trailing edge (Fig. 4 E, G).
base: default
streak:
  opacity: 0.0
ghost:
  enabled: false
echo:
  enabled: true
  count: 4
  interval: 5             # unused while spacing is set
  spacing: 0.4            # feature sizes along the path between echoes: they clear the feature at any speed and pan
  opacity: 0.6
  decay: 0.7
