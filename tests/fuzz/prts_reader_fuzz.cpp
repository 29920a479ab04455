// libFuzzer target for every .prts reader path (the whole-file one through the verifier's checks). The first
// input byte picks the mode: bit 0 set repairs every CRC first (so mutations reach the checks behind them:
// sizes, counts, Draco), the other bits pick the slice size the stream reader is fed with.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "prts/reader.h"
#include "tests/prts_repair.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const uint8_t mode = data[0];
  std::vector<uint8_t> bytes(data + 1, data + size);
  if (mode & 1) prt::testing::RepairCrcs(bytes);

  if (prt::Result<prt::PrtsFile> file = prt::PrtsFile::FromBorrowed(bytes); file.ok()) {
    (void)file->DecodeVerified(1);
  }

  prt::PrtsStreamReader reader(0);
  const size_t slice = 1 + size_t(mode >> 1) * 61;
  bool ok = true;
  for (size_t at = 0; at < bytes.size() && ok; at += slice)
    ok = reader.Feed({bytes.data() + at, std::min(slice, bytes.size() - at)}).ok();
  if (ok && reader.Finish().ok())
    for (;;) {
      prt::Result<std::optional<prt::DecodedCluster>> next = reader.Next();
      if (!next.ok() || !next.value()) break;
    }
  return 0;
}
