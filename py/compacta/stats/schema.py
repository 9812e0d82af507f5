"""The JSON written by `compacta analyze` (doc/statistics.md, "JSON output", is the full description).

Bump SCHEMA_VERSION whenever a key is renamed or removed or its meaning changes; adding keys is allowed
within a version (readers ignore keys they do not know).

Version 2, top level::

  schema, schema_version     "compacta-analysis", 2
  source                     {path, records, format_version}
  parameters                 the run's /parameters attributes
  settings                   {eps_tol, gap_in_radii, gap, rho_c_mode, pressure, jamming_z, states, bins}
  steps                      per record arrays: record, step, rho, sigma_upper, sigma_lower, die_pressure,
                             Z, Z_non_rattlers, n_bulk, n_bulk_non_rattlers, n_rattlers, n_pp_nonzero,
                             n_pw_nonzero, Z_network, isostatic_ratio_network (added within version 2), loaded
  jamming                    {rho_c, Z_c, Z_0, theta, fit} or {error}; both with onset {last_unjammed_rho,
                             first_loaded_rho, width} and network_at_onset {eps, record, rho, Z,
                             isostatic_ratio} or null (added within version 2)
  pressure                   {rho_c, K, beta, [K_over_kappa], fit, sigma, rho_c_mode} or {error}
  compaction_equations       {sigma, initial_density, heckel, kawakita, cooper_eaton}: each {parameters...,
                             form, fit} or {error} (compaction_equations.py, cooper_eaton.py; added within
                             version 2, cooper_eaton after the other two)
  regions                    what bulk, pp, pp_near_wall and pw mean
  forces                     {regions, states: [{record, step, rho, pp, pp_near_wall, pw}]}; each fit has
                             region, identifiable, goodness_of_fit {ks_statistic, ks_p_value, describes_data}
  radii                      {regions, states: [{record, step, rho, pp, pp_near_wall, pw}]}
  fabric                     {bins, states: [{record, step, rho, region, all, strong, near_wall: {all, strong}}]}
  structure                  {neighbours, cutoff, solid_threshold, min_solid_bonds, states: [{record, step, rho,
                             crystalline_fraction_bulk, crystalline_fraction_wall, layered_bond_fraction,
                             q6bar_mean, ..., layering, g_r, q6bar_histogram}]} (structure.summary)
  laguerre                   {facets, definitions, states: [{record, step, rho, die_volume, tiling_error,
                             solid_fraction, hidden, local_density {bulk, near_wall}, zones {bulk_share,
                             bulk_density, wall_density}, profiles {axial, radial},
                             volume_fit, pores, local_law, seconds}]} (laguerre.summary; added within version 2)
  timing                     {seconds, ...}
  branch, reliability        the loading branch the curve fits use; the reliability rules and verdicts
                             (reliability.py); every estimate and fit also has reliability and warnings

Version 2 changed from 1: pp forces, radii and fabric are of bulk contacts (were the whole bed); the
near-wall pair contacts are pp_near_wall; not-identifiable parameters and goodness of fit were added.
Every fitted parameter is {"value": v, "ci95": [low, high]} (an end may be null: not bounded by the data;
"ci95_at_bound": [bool, bool] when an end stopped at a model constraint; "identifiable": false with
"not_identifiable": reason, and ci95 [null, null], when the data do not determine it). A fit that could
not be made is {"error": "why"}. NaN and infinity are written as null.
"""

SCHEMA_NAME = "compacta-analysis"
SCHEMA_VERSION = 2
