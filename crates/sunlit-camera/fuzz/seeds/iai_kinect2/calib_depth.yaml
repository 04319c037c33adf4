%YAML:1.0
---
depthShift: -23.75
