// requires: sf_cluster_fetch
// From x to cluster k: vec4(unit direction, r^2 / r'^2), or zero when the cluster is at
// x (r: its distance from the reference point, r': from x).
vec4 sf_cluster_toward(sampler2D clusters, int side, int k, vec3 x) {
    vec4 q1 = sf_cluster_fetch(clusters, side, k, 1);
    vec3 towards = q1.xyz - x;
    float d2 = dot(towards, towards);
    if (d2 < 1e-18) {
        return vec4(0.0);
    }
    return vec4(towards * inversesqrt(d2), q1.w * q1.w / d2);
}
