"""The shadow budget in effect: Shadow Lamps when set; −1 is every lamp, except under EEVEE,
where only the strongest few cast shadows (its shadow buffer fills with dozens of suns)."""
from vem_lights.core.pipeline.settings import DEFAULTS, Settings


def test_eevee_shadows_the_strongest_few_by_default():
    assert DEFAULTS.shadow_count == -1 and DEFAULTS.eevee_shadow_count > 0
    assert DEFAULTS.shadow_lamps("CYCLES") == -1
    assert DEFAULTS.shadow_lamps("BLENDER_WORKBENCH") == -1
    assert DEFAULTS.shadow_lamps("BLENDER_EEVEE") == DEFAULTS.eevee_shadow_count
    assert DEFAULTS.shadow_lamps("BLENDER_EEVEE_NEXT") == DEFAULTS.eevee_shadow_count
    assert Settings(shadow_count=3).shadow_lamps("BLENDER_EEVEE") == 3
    assert Settings(shadow_count=0).shadow_lamps("CYCLES") == 0
    assert Settings(eevee_shadow_count=5).shadow_lamps("BLENDER_EEVEE") == 5
