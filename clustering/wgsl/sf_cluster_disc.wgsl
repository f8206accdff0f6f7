// requires: sf_cluster_fetch, sf_cluster_toward
// Thesis III, disc to point: the cluster as a disc facing x,
// 2 pi (1 - 1/sqrt(1 + ((2 pi/(2 pi - omega))^2 - 1) r^2/r'^2)), bounded by 2 pi.
fn sf_cluster_disc(clusters: texture_2d<f32>, side: i32, k: i32, x: vec3<f32>,
                   origin: vec3<f32>) -> vec4<f32> {
    const TWO_PI: f32 = 6.28318530717958648;
    let t = sf_cluster_toward(clusters, side, k, x);
    let omega = sf_cluster_fetch(clusters, side, k, 0).w;
    let ratio = TWO_PI / (TWO_PI - omega);
    let tan2 = ratio * ratio - 1.0;
    let disc = TWO_PI * (1.0 - inverseSqrt(1.0 + tan2 * t.w));
    return vec4<f32>(t.xyz, select(0.0, disc, t.w > 0.0));
}
