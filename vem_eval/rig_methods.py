"""The light sets benchmarks/cycles_shadow.py renders and the tests recompute (no bpy): the rig
the add-on bakes, the sampler's default and the baselines."""


def rig_methods():
    """name → f(map, n) → Lights: the rig the add-on bakes (the temporal pipeline on a still map,
    settled: error_target.settled), the sampler's default and the baselines."""
    from vem_eval.baselines import (light_probe_sampling_median_cut_Debevec2005,
                                    light_probe_sampling_variance_minimisation_Viriyothai2009)
    from vem_lights.core.sampling import sampler
    from vem_eval.error_target import settled

    def ours(m, n, **kw):
        return settled(m, n, sanitize=True, **kw)

    def ours_region(m, n):      # the cells' Suns as wide as their areas (the former rig)
        return ours(m, n, tracked_options={"sun_cone": "region"})

    return {"ours": ours,
            "ours:region": lambda m, n: ours_region(m, n),
            "ours:sampler": lambda m, n: sampler.sample_lights(m, n, sanitize=True),
            "median_cut": light_probe_sampling_median_cut_Debevec2005,
            "variance_min": light_probe_sampling_variance_minimisation_Viriyothai2009}
