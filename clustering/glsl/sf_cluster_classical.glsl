// requires: sf_cluster_fetch
// Thesis III, classical (non-localized): cluster k in its direction from the reference
// point `origin`, with its own solid angle. Returns vec4(direction, solid angle).
vec4 sf_cluster_classical(sampler2D clusters, int side, int k, vec3 x, vec3 origin) {
    vec4 q0 = sf_cluster_fetch(clusters, side, k, 0);
    vec3 towards = sf_cluster_fetch(clusters, side, k, 1).xyz - origin;
    float r = length(towards);
    return vec4(r > 0.0 ? towards / r : vec3(0.0), q0.w);
}
