// Tokenise lawset files with the .ddl TextMate grammar, exactly as VS Code does (vscode-textmate on
// vscode-oniguruma), and print the tokens as JSON: {"path": [[{"start", "end", "scopes"}, ...] per line]}.
// tests/test_lsp_grammar.py runs this and checks the scopes against ddlc's own parser.
//
//   node test/tokenize.js FILE...
"use strict";
const fs = require("fs");
const path = require("path");
const vsctm = require("vscode-textmate");
const oniguruma = require("vscode-oniguruma");

const root = path.join(__dirname, "..");
const wasm = fs.readFileSync(path.join(root, "node_modules", "vscode-oniguruma", "release", "onig.wasm")).buffer;
const grammarPath = path.join(root, "syntaxes", "ddl.tmLanguage.json");

const onigLib = oniguruma.loadWASM(wasm).then(() => ({
  createOnigScanner: (patterns) => new oniguruma.OnigScanner(patterns),
  createOnigString: (s) => new oniguruma.OnigString(s),
}));

const registry = new vsctm.Registry({
  onigLib,
  loadGrammar: async (scopeName) => {
    if (scopeName !== "source.ddl") return null;
    const text = fs.readFileSync(grammarPath, "utf8");
    return vsctm.parseRawGrammar(text, grammarPath);
  },
});

async function main() {
  const files = process.argv.slice(2);
  const grammar = await registry.loadGrammar("source.ddl");
  const out = {};
  for (const file of files) {
    const lines = fs.readFileSync(file, "utf8").split("\n");
    let state = vsctm.INITIAL;
    out[file] = lines.map((line) => {
      const r = grammar.tokenizeLine(line, state);
      state = r.ruleStack;
      return r.tokens.map((t) => ({ start: t.startIndex, end: Math.min(t.endIndex, line.length), scopes: t.scopes }));
    });
  }
  process.stdout.write(JSON.stringify(out));
}

main().catch((e) => {
  process.stderr.write(String(e && e.stack ? e.stack : e) + "\n");
  process.exit(1);
});
