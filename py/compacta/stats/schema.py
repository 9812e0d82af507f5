"""The JSON written by `compacta analyze` (doc/statistics.md, "JSON output", is the full description).

Bump SCHEMA_VERSION whenever a key is renamed or removed or its meaning changes; adding keys is allowed
within a version (readers ignore keys they do not know).

Version 1, top level:
  schema, schema_version     "compacta-analysis", 1
  source                     {path, records, format_version}
  parameters                 the run's /parameters attributes
  settings                   {eps_tol, gap_in_radii, gap, rho_c_mode, pressure, jamming_z, states, bins}
  steps                      per record arrays: record, step, rho, sigma_upper, sigma_lower, die_pressure,
                             Z, Z_non_rattlers, n_bulk, n_bulk_non_rattlers, n_rattlers, n_pp_nonzero,
                             n_pw_nonzero, loaded
  jamming                    {rho_c, Z_c, Z_0, theta, fit} or {error}
  pressure                   {rho_c, K, beta, [K_over_kappa], fit, sigma, rho_c_mode} or {error}
  forces                     {states: [{record, step, rho, pp, pw}]}
  radii                      {states: [{record, step, rho, pp, pw}]}
  fabric                     {bins, states: [{record, step, rho, all, strong}]}
  timing                     {seconds, ...}
Every fitted parameter is {"value": v, "ci95": [low, high]} (an end may be null: not bounded by the data;
"ci95_at_bound": [bool, bool] when an end stopped at a model constraint). A fit that could not be made
is {"error": "why"}. NaN and infinity are written as null.
"""

SCHEMA_NAME = "compacta-analysis"
SCHEMA_VERSION = 1
