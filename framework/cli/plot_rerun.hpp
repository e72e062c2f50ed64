#pragma once
// `aippms plot` re-runs the trial it draws, from its line, to get the final field (plot_command.cpp).
#include <cstdint>
#include <filesystem>

#include "aippms/host/configuration.hpp"
#include "aippms/run/simulator.hpp"
#include "plot_results.hpp"

namespace aippms::cli::plot {

// The run configuration a trial line was made with: its components and every resolved parameter.
RunConfiguration configuration_of(const TrialLine& line, const std::filesystem::path& file, const Registry& registry);
// Re-runs the drawn trial to get its final field, but only for about as long as the line says it took:
// plot reads results, it must not run parameters that were edited into a line (iterations = 4e12, say).
// UsageError if it takes longer.
TrialResult rerun_within_record(const TrialLine& line, const std::filesystem::path& file,
                                const RunConfiguration& config, std::uint64_t seed, int trial,
                                const TrialOptions& options);

}  // namespace aippms::cli::plot
