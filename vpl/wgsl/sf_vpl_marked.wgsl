// requires: sf_vpl_weight
// Thesis IV: whether a VPL's contribution c to a pixel needs a shadow ray: more than
// tau of the pixel's unoccluded total (tau = 0: every non-zero one; tau = 1: none).
fn sf_vpl_marked(c: vec3<f32>, total: vec3<f32>, tau: f32) -> bool {
    return sf_vpl_weight(c) > tau * sf_vpl_weight(total);
}
