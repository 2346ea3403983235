#pragma once
// Names and other text from input files written into formats that have rules
// of their own (docs/formats.md#names): JSON holds only valid UTF-8, an XML
// attribute escapes its markup and holds no control character.

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace quadtrack::io {

/// The offset of the first byte that does not belong to a well-formed UTF-8
/// sequence (overlong forms, surrogates and code points above U+10FFFF
/// included); nullopt when `text` is valid UTF-8.
std::optional<std::size_t> invalidUtf8Offset(std::string_view text);

/// The offset of the first control character (U+0000-U+001F, U+007F);
/// nullopt when there is none.
std::optional<std::size_t> controlCharacterOffset(std::string_view text);

/// `text` as the value of an XML attribute in double quotes: & < > " ' as
/// entities. Its bytes are otherwise copied: check controlCharacterOffset
/// first (XML 1.0 cannot hold most control characters at all).
std::string xmlAttribute(std::string_view text);

/// "byte 0xFF at offset 3": what was found at `offset` of `text`, for messages.
std::string byteAt(std::string_view text, std::size_t offset);

}  // namespace quadtrack::io
