import { StrictMode } from 'react';
import { createRoot } from 'react-dom/client';
import { RouterProvider } from 'react-router-dom';
import { adoptWorkspaceFromPath, ensureWorkspace } from './api/workspace';
import { createAppRouter } from './ui/App';
import './ui/app.css';
import './ui/kit/kit.css';

const root = document.getElementById('root');
if (!root) throw new Error('index.html has no #root element');

// A workspace link (/w/<token>) joins that workspace; the first start makes a new one. The
// pages render either way: an unreachable server is reported by each page.
const next = adoptWorkspaceFromPath(window.location.pathname);
if (next) window.history.replaceState(null, '', next);

void ensureWorkspace()
  .catch(() => undefined)
  .then(() =>
    createRoot(root).render(
      <StrictMode>
        <RouterProvider router={createAppRouter()} />
      </StrictMode>,
    ),
  );
