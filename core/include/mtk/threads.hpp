#pragma once
// One thread policy for the whole process. A parser, a filter or the VRNN that may run on
// several threads asks thread_budget() when its caller did not name a number, so work that
// nests (mtk convert -j N runs N conversions, each of which may parse on threads) shares
// the machine instead of multiplying it.

namespace mtk {

// Threads one piece of work may use: what set_thread_budget() set, else the MTK_THREADS
// environment variable (a positive integer), else the cores this process may run on.
// Always at least 1.
unsigned thread_budget();

// Sets the budget for the rest of the process (0: back to the default above). mtk convert
// gives each of its N worker processes max(1, budget / N).
void set_thread_budget(unsigned threads);

}  // namespace mtk
