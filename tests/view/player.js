// Works the player of a paused recording as a user would, in the page
// (tests/view/browse.py evaluates it once the page is ready); its value, an
// object of strings, is what tests/cli/view_browser.sh checks:
//   seek_time      the time shown after the slider was moved to sample 100;
//   play_moved_s   how far the shown time had moved, playing at 0.25x, when
//                  it was first seen 0.1 s or more past where it started ...
//   play_wall_s    ... and after how long on the page's clock (15 s at most:
//                  frames come seldom in a loaded headless browser);
//   paused_still   "true" when the shown time stays put after pause;
//   button         the play button's text after pause.
(async () => {
  const byId = (id) => document.getElementById(id);
  const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));
  const out = {};
  const seek = byId('seek');
  seek.value = '100';
  seek.dispatchEvent(new Event('input'));
  out.seek_time = byId('time').textContent;

  const speed = byId('speed');
  speed.value = '0.25';
  speed.dispatchEvent(new Event('change'));
  const startTime = Number(byId('time').textContent);
  const startWall = performance.now();
  byId('play').click();
  let moved = 0;
  let wall = 0;
  while (moved < 0.1 && wall < 15) {
    await sleep(20);
    wall = (performance.now() - startWall) / 1000;
    moved = Number(byId('time').textContent) - startTime;
  }
  byId('play').click();
  out.play_moved_s = moved.toFixed(3);
  out.play_wall_s = wall.toFixed(3);

  const paused = byId('time').textContent;
  await sleep(1500);
  out.paused_still = String(byId('time').textContent === paused);
  out.button = byId('play').textContent;
  return out;
})();
