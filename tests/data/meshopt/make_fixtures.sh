#!/usr/bin/env bash
# Regenerates the EXT_meshopt_compression fixtures with Debian's gltfpack 0.18
# (meshoptimizer's own encoder), from meshes of ../shared/data. The tests read
# them back and compare with those sources.
set -euo pipefail
cd "$(dirname "$0")"
data=${VISCELL_SHARED_DATA:-../../../../shared/data}
# Quantized positions (KHR_mesh_quantization), compressed vertices and triangles.
gltfpack -i "$data/cad/spot.obj" -o spot_c.glb -c
# Normals and tangents through the OCTAHEDRAL filter, uvs dequantized by KHR_texture_transform.
gltfpack -i "$data/scenes/smallpine/scene.gltf" -o pine_cc.glb -cc
# Text glTF with an external compressed buffer and a fallback buffer file (-cf).
gltfpack -i "$data/scenes/smallpine/scene.gltf" -o pine_cf.gltf -cf
