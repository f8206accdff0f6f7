// requires: sf_cluster_fetch, sf_cluster_toward
// Orientation-corrected point to point (not in the thesis): solid angle * r^2/r'^2 *
// cos(theta')/cos(theta), the cluster's normal against the directions to x and to the
// reference point; bounded by 2 pi, zero when the cluster faces away from x.
float4 sf_cluster_oriented(Texture2D<float4> clusters, int side, int k, float3 x, float3 origin) {
    float4 t = sf_cluster_toward(clusters, side, k, x);
    float4 q0 = sf_cluster_fetch(clusters, side, k, 0);
    float3 p = sf_cluster_fetch(clusters, side, k, 1).xyz;
    float3 a = sf_cluster_fetch(clusters, side, k, 2).xyz;
    float la = length(a);
    float3 facing = la > 0.0 ? a / la : (float3)0.0;
    float3 to_origin = origin - p;
    float cos_o = dot(facing, to_origin) / max(length(to_origin), 1e-9);
    float cos_x = max(-dot(facing, t.xyz), 0.0);
    float omega = q0.w * t.w * cos_x / max(cos_o, 1e-3);
    return float4(t.xyz, min(omega, 6.28318530717958648));
}
