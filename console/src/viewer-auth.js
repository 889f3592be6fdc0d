// Loaded first by rerun's web viewer page (/viewer/, served by the daemon):
// the console's bearer token on the viewer's own requests, for a daemon
// with --token --protect-reads.
//
// The viewer reads the live run over gRPC-web and a recorded run's .rrd
// with fetch(), and rerun gives no way to add a header to them (its proxy
// client sends none). This wraps window.fetch in the viewer's page: a
// request to this page's own origin gets `Authorization: Bearer <token>`,
// the token the console keeps in this tab's sessionStorage (the viewer is a
// frame of the console, same origin, same tab, so it sees the same
// storage). A request to any other origin goes out unchanged, no token is
// ever put in a URL or a cookie, and without a token nothing changes.

(() => {
  const TOKEN_KEY = 'ankle-hil-token';
  const plainFetch = window.fetch.bind(window);
  function token() {
    try { return sessionStorage.getItem(TOKEN_KEY); } catch { return null; }
  }
  window.fetch = function fetchWithToken(input, init) {
    const t = token();
    if (!t) return plainFetch(input, init);
    const request = new Request(input, init);
    if (new URL(request.url).origin !== location.origin || request.headers.has('authorization')) {
      return plainFetch(request);
    }
    const headers = new Headers(request.headers);
    headers.set('Authorization', `Bearer ${t}`);
    return plainFetch(new Request(request, { headers }));
  };
})();
