# plc-view's page (included by the top-level Makefile).
#
# three.js comes from npm at the exact version of package.json and
# package-lock.json, installed with `npm ci` under $(BUILD)/view/npm (never
# in the source tree), and is served locally: no CDN. Out of it:
#   $(BUILD)/view/www/            index.html, app.js, style.css,
#                                 three.module.min.js, addons/controls/OrbitControls.js,
#                                 three.LICENSE: what plc-view serves (--www);
#   $(BUILD)/view/www/standalone.html
#                                 the same page in one file (inline.mjs), the
#                                 template of plc-view --export.
# When npm cannot reach its registry the build says so and fails.

VIEW_WEB_SRC := sim/view/web
VIEW_NPM := $(BUILD)/view/npm
VIEW_WWW := $(BUILD)/view/www
VIEW_THREE := $(VIEW_NPM)/node_modules/three
VIEW_NPM_STAMP := $(VIEW_NPM)/.installed
VIEW_PAGE_FILES := $(addprefix $(VIEW_WWW)/,index.html app.js style.css)
VIEW_THREE_FILES := $(VIEW_WWW)/three.module.min.js $(VIEW_WWW)/addons/controls/OrbitControls.js \
  $(VIEW_WWW)/three.LICENSE
VIEW_STANDALONE := $(VIEW_WWW)/standalone.html

.PHONY: view-www
view-www: $(VIEW_PAGE_FILES) $(VIEW_THREE_FILES) $(VIEW_STANDALONE)
all: view-www

# --prefer-offline: a tarball already in npm's cache is taken from there
# (package-lock.json's integrity is checked either way).
$(VIEW_NPM_STAMP): $(VIEW_WEB_SRC)/package.json $(VIEW_WEB_SRC)/package-lock.json
	@mkdir -p $(VIEW_NPM)
	@echo "  NPM   $(VIEW_NPM) (three.js, npm ci)"
	$(Q)cp $^ $(VIEW_NPM)/
	$(Q)if ! (cd $(VIEW_NPM) && npm ci --prefer-offline --no-audit --no-fund --loglevel=error) >$(VIEW_NPM)/npm.log 2>&1; then \
	  cat $(VIEW_NPM)/npm.log >&2; \
	  echo "web.mk: npm ci failed: plc-view's page needs three.js from the npm registry" \
	    "($$(npm config get registry 2>/dev/null || echo 'npm not found')); is npm installed (make deps) and the registry reachable?" >&2; \
	  exit 1; \
	fi
	$(Q)touch $@

$(VIEW_PAGE_FILES): $(VIEW_WWW)/%: $(VIEW_WEB_SRC)/%
	@mkdir -p $(@D)
	$(Q)cp $< $@

$(VIEW_WWW)/three.module.min.js: $(VIEW_NPM_STAMP)
	@mkdir -p $(@D)
	$(Q)cp $(VIEW_THREE)/build/three.module.min.js $@

$(VIEW_WWW)/addons/controls/OrbitControls.js: $(VIEW_NPM_STAMP)
	@mkdir -p $(@D)
	$(Q)cp $(VIEW_THREE)/examples/jsm/controls/OrbitControls.js $@

$(VIEW_WWW)/three.LICENSE: $(VIEW_NPM_STAMP)
	@mkdir -p $(@D)
	$(Q)cp $(VIEW_THREE)/LICENSE $@

$(VIEW_STANDALONE): $(VIEW_WEB_SRC)/inline.mjs $(VIEW_PAGE_FILES) $(VIEW_THREE_FILES)
	@echo "  PAGE  $@"
	$(Q)node $< $(VIEW_WWW) $@.tmp && mv $@.tmp $@
