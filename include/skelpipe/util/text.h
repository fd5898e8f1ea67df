// Text that goes into reports (terminal, XML, HTML): whatever names a bad file holds, what is
// written stays valid UTF-8 and safe for its reader.
#pragma once

#include <string>
#include <string_view>

namespace skelpipe {

// Valid UTF-8 with control characters (but tab) replaced: invalid sequences become U+FFFD,
// C0 controls and DEL become '?'.
std::string clean_text(std::string_view in);

// clean_text() with & < > " ' as XML character references: text or attribute value of XML and
// of HTML alike.
std::string xml_escape(std::string_view in);

}  // namespace skelpipe
