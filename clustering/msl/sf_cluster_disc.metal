// requires: sf_cluster_fetch, sf_cluster_toward
// Thesis III, disc to point: the cluster as a disc facing x,
// 2 pi (1 - 1/sqrt(1 + ((2 pi/(2 pi - omega))^2 - 1) r^2/r'^2)), bounded by 2 pi.
float4 sf_cluster_disc(texture2d<float> clusters, int side, int k, float3 x, float3 origin) {
    const float TWO_PI = 6.28318530717958648;
    float4 t = sf_cluster_toward(clusters, side, k, x);
    float omega = sf_cluster_fetch(clusters, side, k, 0).w;
    float ratio = TWO_PI / (TWO_PI - omega);
    float tan2 = ratio * ratio - 1.0;
    float disc = TWO_PI * (1.0 - rsqrt(1.0 + tan2 * t.w));
    return float4(t.xyz, t.w > 0.0 ? disc : 0.0);
}
