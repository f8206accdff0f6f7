// requires: sf_cluster_fetch, sf_cluster_toward
// Thesis III, point to point: solid angle * r^2 / r'^2, bounded by 2 pi.
// Returns float4(direction from x, solid angle from x).
float4 sf_cluster_point(texture2d<float> clusters, int side, int k, float3 x, float3 origin) {
    float4 t = sf_cluster_toward(clusters, side, k, x);
    float omega = sf_cluster_fetch(clusters, side, k, 0).w;
    return float4(t.xyz, min(omega * t.w, 6.28318530717958648));
}
