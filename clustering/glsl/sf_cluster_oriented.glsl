// requires: sf_cluster_fetch, sf_cluster_toward
// Orientation-corrected point to point (not in the thesis): solid angle * r^2/r'^2 *
// cos(theta')/cos(theta), the cluster's normal against the directions to x and to the
// reference point; bounded by 2 pi, zero when the cluster faces away from x.
vec4 sf_cluster_oriented(sampler2D clusters, int side, int k, vec3 x, vec3 origin) {
    vec4 t = sf_cluster_toward(clusters, side, k, x);
    vec4 q0 = sf_cluster_fetch(clusters, side, k, 0);
    vec3 p = sf_cluster_fetch(clusters, side, k, 1).xyz;
    vec3 a = sf_cluster_fetch(clusters, side, k, 2).xyz;
    float la = length(a);
    vec3 facing = la > 0.0 ? a / la : vec3(0.0);
    vec3 to_origin = origin - p;
    float cos_o = dot(facing, to_origin) / max(length(to_origin), 1e-9);
    float cos_x = max(-dot(facing, t.xyz), 0.0);
    float omega = q0.w * t.w * cos_x / max(cos_o, 1e-3);
    return vec4(t.xyz, min(omega, 6.28318530717958648));
}
