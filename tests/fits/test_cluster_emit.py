"""The clustering effect's share of the shader file: it compiles for every target,
variant and lobe (glslang), names come only through the identifier filter and comments
are escaped, and what cannot be emitted is refused."""

from __future__ import annotations

import pytest

from shadefit import clustering, fits, glrun
from shadefit.fresnel import ColourSettings


def _item(**changes: object) -> fits.EmittedReceiver:
    base = {
        "name": "copper_ball",
        "point": "centre",
        "probe": (0.0, 1.5, 0.0),
        "side": 8,
        "variant": "oriented",
        "lobe": clustering.Lobe.parse("ggx:0.3"),
        "fresnel": "fresnel_cu",
        "albedo": None,
        "cube_size": 128,
        "errors": "glossy_rmse 0.005",
    }
    base.update(changes)
    return fits.EmittedReceiver(**base)  # type: ignore[arg-type]


def _file(items: list[fits.EmittedReceiver], target: str) -> str:
    fresnel = fits.ShaderPart(
        title="test Fresnel",
        header=(),
        library="",
        body="vec3 fresnel_cu(float c) { return vec3(0.95, 0.64, 0.54); }",
    )
    return fits.assemble_glsl(
        [fresnel, fits.clustering_part(items, target)],
        version="0",
        command="test",
        settings=ColourSettings(),
        target=target,
    )


@pytest.mark.usefixtures("glslang")
@pytest.mark.parametrize("target", sorted(fits.GLSL_TARGETS))
def test_every_variant_and_lobe_compiles(target: str) -> None:
    items = [
        _item(
            name=f"r_{v}_{lobe.replace(':', '_').replace('.', '_')}",
            variant=v,
            lobe=clustering.Lobe.parse(lobe),
            fresnel=None if lobe == "diffuse" else "fresnel_cu",
            albedo=(0.8, 0.8, 0.78) if lobe == "diffuse" else None,
        )
        for v in clustering.VARIANTS
        for lobe in ("diffuse", "phong:64", "ggx:0.3")
    ]
    source = _file(items, target)
    glrun.validate_glsl(source, "frag", name=f"clustering_{target}")
    assert source.count("vec4 sf_cluster_reduce(") == 1  # the library once


def test_names_cannot_inject_glsl() -> None:
    source = _file([_item(name="Ball\n#define x */ \\", point="p\n#error")], "330")
    directives = [line for line in source.splitlines() if line.lstrip().startswith("#")]
    assert all(
        d.startswith(("#version", "#ifndef SF_", "#define SF_", "#endif")) for d in directives
    ), directives
    assert "\\" not in source  # no comment continues onto the next line
    assert "vec3 clustering_ball_define_x(" in source
    assert "SF_BALL_DEFINE_X_SIDE = 8;" in source


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"variant": "nearest"}, "unknown variant"),
        ({"side": 3}, "do not divide"),
        ({"side": 0}, "clusters a face side"),
        ({"fresnel": None}, "needs a GLSL Fresnel function"),
        ({"fresnel": "fresnel cu();"}, "needs a GLSL Fresnel function"),
        ({"lobe": clustering.Lobe("diffuse"), "albedo": None}, "needs an albedo"),
        ({"lobe": clustering.Lobe("diffuse"), "albedo": (1.2, 0.5, 0.5)}, "needs an albedo"),
    ],
)
def test_what_cannot_be_emitted_is_refused(changes: dict[str, object], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        fits.clustering_part([_item(**changes)], "330")


def test_two_receivers_may_not_share_a_name() -> None:
    with pytest.raises(ValueError, match="share a GLSL name"):
        fits.clustering_part([_item(name="a-b"), _item(name="a_b")], "330")
    with pytest.raises(ValueError, match="no receivers"):
        fits.clustering_part([], "330")
