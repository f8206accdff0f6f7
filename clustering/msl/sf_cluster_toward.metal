// requires: sf_cluster_fetch
// From x to cluster k: float4(unit direction, r^2 / r'^2), or zero when the cluster is
// at x (r: its distance from the reference point, r': from x).
float4 sf_cluster_toward(texture2d<float> clusters, int side, int k, float3 x) {
    float4 q1 = sf_cluster_fetch(clusters, side, k, 1);
    float3 towards = q1.xyz - x;
    float d2 = dot(towards, towards);
    if (d2 < 1e-18) {
        return float4(0.0);
    }
    return float4(towards * rsqrt(d2), q1.w * q1.w / d2);
}
