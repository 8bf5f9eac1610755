// Where the API is and which key it needs: `?api=URL` or the saved base URL (empty: this page's
// origin, the usual case of `subflow serve` serving the page), and the API key, kept in this
// browser's localStorage only (never put in the page's URL).

const BASE_KEY = 'subflow.apiBase';
const KEY_KEY = 'subflow.apiKey';

export function loadConnection(params) {
  return {
    baseUrl: params.get('api') ?? localStorage.getItem(BASE_KEY) ?? '',
    apiKey: localStorage.getItem(KEY_KEY) ?? '',
  };
}

export function saveConnection({ baseUrl, apiKey }) {
  if (baseUrl) localStorage.setItem(BASE_KEY, baseUrl); else localStorage.removeItem(BASE_KEY);
  if (apiKey) localStorage.setItem(KEY_KEY, apiKey); else localStorage.removeItem(KEY_KEY);
}
