// render_view_html: the page embeds the result and nothing in it can end the data block early.
#include <gtest/gtest.h>

#include <limits>
#include <string>

#include "slung/core/error.hpp"
#include "slung/view/view.hpp"

namespace {

using nlohmann::json;

json tiny_result() {
  return json{{"format", "slung-result/1"},
              {"system", "single"},
              {"command", "plan"},
              {"status", "solved"},
              {"message", "ok"},
              {"scenario", {{"name", "tiny"}}},
              {"trajectory",
               {{"t", {0.0, 0.01}},
                {"load", {{"position", {{0, 0, 1}, {0.01, 0, 1}}}}},
                {"vehicles", json::array({{{"position", {{0, 0, 2}, {0.01, 0, 2}}}}})},
                {"cables", json::array()}}}};
}

// The text between <script id="slung-data" ...> and the next </script>, as the HTML parser sees it.
std::string data_block(const std::string& html) {
  const std::string open = "<script id=\"slung-data\" type=\"application/json\">";
  const auto a = html.find(open);
  if (a == std::string::npos) return {};
  const auto b = html.find("</script>", a + open.size());
  return html.substr(a + open.size(), b - a - open.size());
}

TEST(View, ThrowsWhenBuiltWithoutViewer) {
  if (slung::view::viewer_available()) GTEST_SKIP() << "viewer is built in";
  try {
    (void)slung::view::render_view_html(tiny_result());
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("without the viewer"), std::string::npos) << e.what();
  }
}

TEST(View, EmbedsTheResultOnce) {
  if (!slung::view::viewer_available()) GTEST_SKIP() << "built without the viewer";
  const json r = tiny_result();
  const std::string html = slung::view::render_view_html(r);
  EXPECT_EQ(html.rfind("<!doctype html>", 0), 0u);
  EXPECT_EQ(html.find("__SLUNG_RESULT__"), std::string::npos);
  const std::string block = data_block(html);
  ASSERT_FALSE(block.empty());
  EXPECT_EQ(json::parse(block), r);  // the data survives byte for byte as JSON
  // Self-contained: no external scripts, styles or fetches.
  EXPECT_EQ(html.find("<script src"), std::string::npos);
  EXPECT_EQ(html.find("<link rel=\"stylesheet\""), std::string::npos);
}

TEST(View, EscapesScriptEndInStrings) {
  if (!slung::view::viewer_available()) GTEST_SKIP() << "built without the viewer";
  json r = tiny_result();
  r["message"] = "bad </script><script>alert(1)</script> <!-- and </SCRIPT >";
  r["scenario"]["name"] = "</script";
  const std::string html = slung::view::render_view_html(r);
  const std::string block = data_block(html);
  EXPECT_EQ(block.find('<'), std::string::npos) << "a '<' inside the data block";
  const json back = json::parse(block);
  EXPECT_EQ(back["message"], r["message"]);
  EXPECT_EQ(back["scenario"]["name"], "</script");
}

TEST(View, NonFiniteNumbersBecomeNull) {
  if (!slung::view::viewer_available()) GTEST_SKIP() << "built without the viewer";
  json r = tiny_result();
  r["metrics"] = {{"cost", std::numeric_limits<double>::quiet_NaN()}};
  const json back = json::parse(data_block(slung::view::render_view_html(r)));
  EXPECT_TRUE(back["metrics"]["cost"].is_null());
}

TEST(View, RejectsANonObject) {
  if (!slung::view::viewer_available()) GTEST_SKIP() << "built without the viewer";
  EXPECT_THROW((void)slung::view::render_view_html(json::array({1, 2})), slung::InvalidInput);
}

}  // namespace
