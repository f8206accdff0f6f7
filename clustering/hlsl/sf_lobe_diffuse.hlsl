// Thesis III, diffuse: a light of solid angle omega in unit direction l weighs
// max(0, n.l) omega (the sum is the irradiance). Returns float2(weight, Fresnel cosine).
float2 sf_lobe_diffuse(float3 n, float3 v, float3 l, float omega) {
    return float2(max(dot(n, l), 0.0) * omega, 1.0);
}
