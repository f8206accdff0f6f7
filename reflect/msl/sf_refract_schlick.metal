// Schlick's reflectance of a dielectric of relative index eta (> 1) at the cosine c of
// the angle outside it: F0 = ((eta - 1)/(eta + 1))^2, F0 + (1 - F0)(1 - c)^5.
float sf_refract_schlick(float eta, float c) {
    float f0 = (eta - 1.0) / (eta + 1.0);
    f0 *= f0;
    float m = 1.0 - c;
    float m2 = m * m;
    return f0 + (1.0 - f0) * (m2 * m2 * m);
}
