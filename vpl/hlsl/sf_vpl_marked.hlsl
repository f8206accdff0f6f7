// requires: sf_vpl_weight
// Thesis IV: whether a VPL's contribution c to a pixel needs a shadow ray: more than
// tau of the pixel's unoccluded total (tau = 0: every non-zero one; tau = 1: none).
bool sf_vpl_marked(float3 c, float3 total, float tau) {
    return sf_vpl_weight(c) > tau * sf_vpl_weight(total);
}
