// requires: sf_cluster_fetch, sf_cluster_toward
// Thesis III, point to point: solid angle * r^2 / r'^2, bounded by 2 pi.
// Returns vec4(direction from x, solid angle from x).
vec4 sf_cluster_point(sampler2D clusters, int side, int k, vec3 x, vec3 origin) {
    vec4 t = sf_cluster_toward(clusters, side, k, x);
    float omega = sf_cluster_fetch(clusters, side, k, 0).w;
    return vec4(t.xyz, min(omega * t.w, 6.28318530717958648));
}
