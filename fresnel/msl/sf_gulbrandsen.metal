// requires: sf_conductor
// Gulbrandsen 2014, "Artist friendly metallic Fresnel", JCGT 3(4): reflectivity r in
// [0, 1) and edge tint g in [0, 1] to (n, k), then exact Fresnel.
float3 sf_gulbrandsen(float cos_theta, float3 r, float3 g) {
    float3 root = sqrt(r);
    float3 n = g * (1.0 - r) / (1.0 + r) + (1.0 - g) * (1.0 + root) / (1.0 - root);
    float3 k2 = (r * (n + 1.0) * (n + 1.0) - (n - 1.0) * (n - 1.0)) / (1.0 - r);
    return sf_conductor(cos_theta, n, sqrt(max(k2, float3(0.0))));
}
