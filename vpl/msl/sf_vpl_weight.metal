// Thesis IV: the scalar a contribution is thresholded by (the mean of its RGB).
float sf_vpl_weight(float3 c) {
    return dot(c, float3(1.0 / 3.0));
}
