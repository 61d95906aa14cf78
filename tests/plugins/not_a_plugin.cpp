// A shared library without the mtk entry symbol.
extern "C" int not_a_plugin_answer() { return 42; }
