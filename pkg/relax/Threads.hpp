#pragma once

namespace compacta {

// The threads the energy evaluation runs on (OpenMP). One by default: a campaign runs one process per core,
// and every result is the same bits whatever the count (EnergyModel), so more threads only shorten the wall
// time of a single run on a machine with idle cores.
int threads();
// n >= 1; an InputError otherwise.
void setThreads(int n);

}  // namespace compacta
