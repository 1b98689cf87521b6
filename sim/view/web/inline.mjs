// Builds the exported pages' template, standalone.html: plc-view's page as
// one file that opens from file:// with no server.
//
//   node inline.mjs WWW_DIR OUT.html
//
// WWW_DIR holds the served page (index.html, style.css, app.js) and three.js
// as the server serves them (three.module.min.js,
// addons/controls/OrbitControls.js). A page opened from file:// may not load
// module scripts from files, so:
//   - three.js and OrbitControls become data: URLs in the page's own import
//     map: the modules run as published, byte for byte, and their imports of
//     'three' resolve through the same map as in the served page, to one
//     instance; Chromium loads module scripts from data: URLs in any page;
//   - the app is the same app.js, inline, as a module script;
//   - the style sheet is inline;
//   - a classic script holding only the placeholder comment comes before the
//     app: plc-view --export puts window.PLC_VIEW_SCENE and
//     window.PLC_VIEW_TIMELINE there, and a classic script runs before any
//     module script.
// Every step must match exactly once; anything else is an error (exit 1).
import { readFileSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';

const PLACEHOLDER = '/*PLC_VIEW_' + 'DATA*/';

function fail(message) {
  process.stderr.write(`inline.mjs: ${message}\n`);
  process.exit(1);
}

function replaceOnce(text, pattern, replacement, what) {
  const count = text.split(pattern).length - 1;
  if (count !== 1) {
    fail(`index.html: expected exactly one ${what} (${JSON.stringify(pattern)}), found ${count}`);
  }
  // A function, so that "$" in the replacement is taken literally.
  return text.replace(pattern, () => replacement);
}

// Text put inside a <script> or <style> element must not end it early or
// open an HTML comment there.
function checkInlinable(name, text) {
  for (const bad of ['</script', '</style', '<!--']) {
    if (text.toLowerCase().includes(bad)) {
      fail(`${name} contains "${bad}" and cannot be inlined`);
    }
  }
  if (text.includes(PLACEHOLDER)) {
    fail(`${name} contains the data placeholder`);
  }
}

function dataUrl(path) {
  return `data:text/javascript;base64,${readFileSync(path).toString('base64')}`;
}

const [www, out] = process.argv.slice(2);
if (!www || !out) {
  fail('usage: node inline.mjs WWW_DIR OUT.html');
}
let html = readFileSync(join(www, 'index.html'), 'utf8');
const css = readFileSync(join(www, 'style.css'), 'utf8');
const app = readFileSync(join(www, 'app.js'), 'utf8');
checkInlinable('style.css', css);
checkInlinable('app.js', app);

const firstComment = html.slice(html.indexOf('<!--'), html.indexOf('-->') + 3);
html = replaceOnce(html, firstComment,
  "<!-- plc-view's exported page: the page, three.js (MIT, (c) three.js authors, inside the\n" +
  '     import map) and one recording in one file; made by plc-view --export. -->', 'leading comment');
html = replaceOnce(html, '<link rel="stylesheet" href="style.css">', `<style>\n${css}</style>`, 'style sheet link');
const importMap = {
  imports: {
    three: dataUrl(join(www, 'three.module.min.js')),
    'three/addons/controls/OrbitControls.js': dataUrl(join(www, 'addons/controls/OrbitControls.js')),
  },
};
html = replaceOnce(html,
  '{"imports": {"three": "./three.module.min.js", "three/addons/": "./addons/"}}',
  JSON.stringify(importMap), 'import map');
html = replaceOnce(html, '<script type="module" src="app.js"></script>',
  `<script>${PLACEHOLDER}</script>\n<script type="module">\n${app}</script>`, 'app script');

const placeholders = html.split(PLACEHOLDER).length - 1;
if (placeholders !== 1) {
  fail(`the page holds ${placeholders} data placeholders, expected exactly one`);
}
writeFileSync(out, html);
