// The `channels` table's row of a catalogue channel (channel_catalogue.h), at `position` in the
// run's report order.
#pragma once

#include <cstdint>

#include "db/rows.h"
#include "eval/monitor/channel_catalogue.h"

namespace pcid::eval {

db::ChannelRow CatalogueChannelRow(ChannelId id, std::int64_t position);

}  // namespace pcid::eval
