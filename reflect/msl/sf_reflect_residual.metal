// requires: sf_reflect_usable
// The residual f(d) = 1 - |p|/|p'| of thesis II at p = x + r d (positions relative to
// the reference point): zero on the stored surface, positive in front of it. `ok` turns
// false where the stored distance is unusable (the residual is then 0).
float sf_reflect_residual(texturecube<float> environment, sampler environment_sampler,
                          float3 x, float3 r, float d, thread bool& ok) {
    float3 p = x + r * d;
    float len = length(p);
    if (len < 1e-9) {
        p = r;
    }
    float stored = environment.sample(environment_sampler, p, level(0.0)).a;
    if (!sf_reflect_usable(stored)) {
        ok = false;
        return 0.0;
    }
    return 1.0 - len / stored;
}
