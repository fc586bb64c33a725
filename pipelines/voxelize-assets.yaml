# repair -> voxelize -> check voxelize, per asset, at three resolutions.
#   scripts/pipeline.sh pipelines/voxelize-assets.yaml
# Every key, for every pipeline config:
#   assets       a folder (searched recursively for .obj .ply .off .stl .gltf
#                .glb .drc, also .gz), a file, or a list of them; paths are
#                relative to the working folder
#   root         optional: outputs mirror the assets' paths relative to it
#                (default: the one folder given, else the assets' common folder)
#   out          the output folder: OUT/<asset path>/<step>/<variant>.json
#                (the step's envelope) with its data files beside it,
#                OUT/<asset path>/logs/, OUT/report/{summary.csv,summary.md,report.html}
#   steps        in order, from: info repair voxelize check_voxelize visibility
#                penumbra simplify evaluate (later steps take repair's mesh)
#   params       per step, the viscell flags without the dashes (true: a bare
#                flag, a list: its values, a list of lists: a repeated flag);
#                'variants' (in one step only) runs that step and the step
#                that checks it once per named set of flags
#   overrides    per asset path, per step: flags that replace the params
#   threads      per step: viscell --threads of each job (default 1; the
#                assets run in parallel)
#   mesh_format  the format of repaired and simplified meshes (default ply)
#   grid_format  voxelize output: npy (default), binvox or exr
#   viscell      the binary (default build/viscell; $VISCELL overrides)
assets:
  - ../shared/data/cad/spot.obj
  - ../shared/data/cad/fandisk.obj
  - ../shared/data/broken/heart.stl
  - ../shared/data/scans/bunny-closed.off
  - ../shared/data/broken/conrod.stl   # repaired without fallbacks (overrides): fails alone, the others go on
out: results/voxelize-assets
steps: [repair, voxelize, check_voxelize]
# The local steps alone cannot close conrod.stl (its default, the arrangement
# fallback, can): the example shows one asset failing while the others go on.
overrides:
  broken/conrod.stl:
    repair: {fallback: "off"}
params:
  repair: {}
  voxelize:
    mode: solid
    variants:
      res64: {res: 64}
      res128: {res: 128}
      res256: {res: 256}
  check_voxelize: {}
