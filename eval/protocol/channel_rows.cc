#include "eval/protocol/channel_rows.h"

#include <cmath>
#include <string>

namespace pcid::eval {

db::ChannelRow CatalogueChannelRow(ChannelId id, std::int64_t position) {
  const ChannelInfo& c = Info(id);
  db::ChannelRow row;
  row.channel = std::string(c.name);
  row.position = position;
  row.kind = std::string(KindName(c.kind));
  row.label = std::string(c.label);
  row.definition = std::string(c.definition);
  row.equation = std::string(c.equation);
  row.table1_row = std::string(c.table1_row);
  row.supports = std::string(c.supports);
  row.does_not_establish = std::string(c.does_not_establish);
  row.diagnostic_vector = c.diagnostic_vector;
  row.binary = c.binary;
  if (!std::isnan(c.paper_auc)) row.paper_auc = c.paper_auc;
  if (!std::isnan(c.paper_ap)) row.paper_ap = c.paper_ap;
  return row;
}

}  // namespace pcid::eval
