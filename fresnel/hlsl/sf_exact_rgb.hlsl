// requires: sf_conductor
// Exact Fresnel with one (n, k) per channel: itself an approximation of the spectral truth.
float3 sf_exact_rgb(float cos_theta, float3 n, float3 k) {
    return sf_conductor(cos_theta, n, k);
}
