// requires: sf_cluster_fetch
// Thesis III, classical (non-localized): cluster k in its direction from the reference
// point `origin`, with its own solid angle. Returns float4(direction, solid angle).
float4 sf_cluster_classical(Texture2D<float4> clusters, int side, int k, float3 x, float3 origin) {
    float4 q0 = sf_cluster_fetch(clusters, side, k, 0);
    float3 towards = sf_cluster_fetch(clusters, side, k, 1).xyz - origin;
    float r = length(towards);
    return float4(r > 0.0 ? towards / r : (float3)0.0, q0.w);
}
