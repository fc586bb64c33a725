# repair -> simplify -> evaluate, per asset: QEM and meshoptimizer at three
# ratios and the view-dependent method with a proven bound, each measured by
# the independent evaluation from a half-space viewcell one bounding-box
# diagonal above each asset (halfspace-above-bbox: a pipeline convenience
# that becomes --halfspace per asset). Keys: see voxelize-assets.yaml.
#   scripts/pipeline.sh pipelines/simplify-assets.yaml            # about 2 minutes on 2 cores
# One asset, because vd is slow on larger ones (issue 15): on the 12.9k-
# triangle fandisk each vd variant ran over 5 minutes here. Add assets (or a
# folder) to the list; drop the vd variants for a quick batch.
assets:
  - ../shared/data/cad/spot.obj
out: results/simplify-assets
steps: [repair, simplify, evaluate]
params:
  repair: {}
  simplify:
    halfspace-above-bbox: 1.0
    samples: 0            # the evaluate step measures
    variants:
      qem-0.5: {method: qem, ratio: 0.5}
      qem-0.25: {method: qem, ratio: 0.25}
      qem-0.1: {method: qem, ratio: 0.1}
      meshopt-0.5: {method: meshopt, ratio: 0.5}
      meshopt-0.25: {method: meshopt, ratio: 0.25}
      meshopt-0.1: {method: meshopt, ratio: 0.1}
      vd-0.5deg: {method: vd, theta-deg: 0.5, ratio: 0.1}
      vd-1deg: {method: vd, theta-deg: 1.0, ratio: 0.1}
  evaluate:
    samples: 10000
